/* animkit.io.x._xtext: the text .x tokenizer and its number conversion in one pass (optional, compiled).
 *
 * The same tokens as animkit/io/x/tokens.py's regular expression _TEXT (finditer up to the
 * last byte that is not whitespace, ',' or ';'), and the same numbers as its vectorised
 * plain-decimal path (decimals.plain_values): the Python code is the reference and the
 * fallback, and the tests compare the two on the corpus and on random text.
 *
 *   tokenize(data) -> (kinds, values, offsets, every, ranges)     on success
 *                  -> (None, offset, code, length)                 at the first bad token
 *
 * kinds, values, offsets: lists as TokenStream holds them (a NUMS value is (start, end));
 * every: bytes of float64, the plain decimals of every NUMS token made only of them, in
 * order; ranges: {start: (lo, hi)} slices of every for those tokens (the others are left
 * to tokens.numbers, which parses them and reports their errors).  Error codes: 1 a name
 * longer than MAX_NAME_BYTES, 2 a string without its closing quote, 3 a string longer than
 * MAX_NAME_BYTES, 4 a GUID without its closing '>'.
 *
 * Plain CPython C API and the buffer protocol (no NumPy headers).  Time and memory are
 * linear in the input: every byte is looked at a bounded number of times.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { WORD, STRING, OPEN, CLOSE, GUID, NUMS, TEMPLATE, PUNCT };
enum { ERR_NAME = 1, ERR_STRING_OPEN = 2, ERR_STRING_LONG = 3, ERR_GUID_OPEN = 4 };

#define MAX_NAME_BYTES 4096

/* byte classes */
#define C_WS 1      /* \s of a bytes pattern: space \t \n \r \f \v */
#define C_SEP 2     /* separators before a token: C_WS and , ; */
#define C_RUN 4     /* continues a run of numbers: - + 0-9 . , ; and C_WS */
#define C_NOTAFTER 8 /* may not follow a run of numbers: a-z A-Z 0-9 _ # " */
#define C_WORDSTOP 16 /* ends a name: C_WS { } " , ; < > [ ] ( ) */
#define C_NUMSEP 32 /* separates numbers inside a run (what tokens._SEPARATORS makes a space) */
#define C_DIGIT 64
#define C_UPPER 128

static unsigned char cls[256];

static void init_classes(void) {
    const char *ws = " \t\n\r\f\v";
    for (const char *p = ws; *p; p++) cls[(unsigned char)*p] |= C_WS | C_SEP | C_RUN | C_WORDSTOP;
    cls[','] |= C_SEP | C_RUN | C_WORDSTOP | C_NUMSEP;
    cls[';'] |= C_SEP | C_RUN | C_WORDSTOP | C_NUMSEP;
    const char *numsep = " \t\n\r";
    for (const char *p = numsep; *p; p++) cls[(unsigned char)*p] |= C_NUMSEP;
    for (int c = '0'; c <= '9'; c++) cls[c] |= C_RUN | C_NOTAFTER | C_DIGIT;
    cls['-'] |= C_RUN;
    cls['+'] |= C_RUN;
    cls['.'] |= C_RUN;
    for (int c = 'a'; c <= 'z'; c++) cls[c] |= C_NOTAFTER;
    for (int c = 'A'; c <= 'Z'; c++) cls[c] |= C_NOTAFTER | C_UPPER;
    cls['_'] |= C_NOTAFTER;
    cls['#'] |= C_NOTAFTER;
    cls['"'] |= C_NOTAFTER | C_WORDSTOP;
    const char *stops = "{}<>[]()";
    for (const char *p = stops; *p; p++) cls[(unsigned char)*p] |= C_WORDSTOP;
}

static const double POW10[16] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

/* End of the run of numbers starting at p (which starts like a number), or -1: the regex
 *   [-+]?\.?[0-9] RUN* (?:(?:[eE][-+]?[0-9]|\#[A-Z]++) RUN*)* (?![a-zA-Z0-9_#"])
 * with backtracking, i.e. the longest end of the run that the look-ahead allows. */
static Py_ssize_t number_run(const unsigned char *d, Py_ssize_t p, Py_ssize_t end) {
    Py_ssize_t i = p;
    if (i < end && (d[i] == '-' || d[i] == '+')) i++;
    if (i < end && d[i] == '.') i++;
    if (i >= end || !(cls[d[i]] & C_DIGIT)) return -1;
    i++;
    Py_ssize_t best = (i >= end || !(cls[d[i]] & C_NOTAFTER)) ? i : -1;
    while (i < end) {
        unsigned char c = d[i];
        if (cls[c] & C_RUN) {
            i++;
        } else if ((c == 'e' || c == 'E') && i + 1 < end &&
                   ((cls[d[i + 1]] & C_DIGIT) ||
                    ((d[i + 1] == '-' || d[i + 1] == '+') && i + 2 < end && (cls[d[i + 2]] & C_DIGIT)))) {
            i += (cls[d[i + 1]] & C_DIGIT) ? 2 : 3;
        } else if (c == '#' && i + 1 < end && (cls[d[i + 1]] & C_UPPER)) {
            i += 2;
            while (i < end && (cls[d[i]] & C_UPPER)) i++;
        } else {
            break;
        }
        if (i >= end || !(cls[d[i]] & C_NOTAFTER)) best = i;
    }
    return best;
}

typedef struct {
    PyObject *bytes; /* the numbers are written straight into the bytes object handed back (no copy at the end) */
    double *v;
    Py_ssize_t n, cap, hint; /* hint: first capacity (numbers; a quarter of the bytes: one number per 4 bytes is dense) */
} Values;

#define VALUES_FIRST_MAX ((Py_ssize_t)1 << 18) /* numbers: a first buffer of 2 MiB at most (a body of 1 MiB), then doubled */

/* Room for more numbers (the buffer made or doubled); -1 on memory failure. */
static __attribute__((noinline)) int values_grow(Values *out) {
    Py_ssize_t cap = out->cap ? 2 * out->cap : (out->hint > 4096 ? out->hint : 4096);
    if (!out->cap && cap > VALUES_FIRST_MAX) cap = VALUES_FIRST_MAX;  /* the hint is a bound, the buffer is traced */
    if (cap > PY_SSIZE_T_MAX / (Py_ssize_t)sizeof(double)) return -1;
    if (out->bytes == NULL) out->bytes = PyBytes_FromStringAndSize(NULL, cap * (Py_ssize_t)sizeof(double));
    else if (_PyBytes_Resize(&out->bytes, cap * (Py_ssize_t)sizeof(double)) < 0) out->bytes = NULL;  /* freed */
    if (out->bytes == NULL) {
        PyErr_Clear();
        return -1;
    }
    out->v = (double *)PyBytes_AS_STRING(out->bytes);  /* ob_sval sits 8-byte aligned */
    out->cap = cap;
    return 0;
}

static inline int values_push(Values *out, double x) {
    if (out->n == out->cap && values_grow(out) < 0) return -1;
    out->v[out->n++] = x;
    return 0;
}

/* The bytes of the n numbers written (a new reference; the buffer is cut to size, or made empty), or NULL. */
static PyObject *values_take(Values *out) {
    PyObject *bytes = out->bytes;
    out->bytes = NULL;
    out->v = NULL;
    if (bytes == NULL) return PyBytes_FromStringAndSize(NULL, 0);
    if (_PyBytes_Resize(&bytes, out->n * (Py_ssize_t)sizeof(double)) < 0) return NULL;
    return bytes;
}

/* The plain decimals of the run d[s:e] appended to out; 0 when the run holds anything else
 * (then nothing is kept), -1 on memory failure.  decimals.plain_values' rules: [-]digits[.digits],
 * 1 to 15 digits, value = mantissa / 10**(digits after the point), one rounding. */
static int plain_run(const unsigned char *d, Py_ssize_t s, Py_ssize_t e, Values *out) {
    Py_ssize_t mark = out->n;
    Py_ssize_t i = s;
    while (i < e) {
        if (cls[d[i]] & C_NUMSEP) {
            i++;
            continue;
        }
        int neg = 0, digits = 0, dot = -1, ok = 1;
        uint64_t mant = 0;
        if (d[i] == '-') {
            neg = 1;
            i++;
        }
        for (; i < e && !(cls[d[i]] & C_NUMSEP); i++) {
            unsigned char c = d[i];
            if (cls[c] & C_DIGIT) {
                if (digits < 15) mant = mant * 10 + (uint64_t)(c - '0');
                digits++;
            } else if (c == '.' && dot < 0) {
                dot = digits;
            } else {
                ok = 0; /* a second '.', a '-' inside, or any other byte */
            }
        }
        if (!ok || digits < 1 || digits > 15) {
            out->n = mark;
            return 0;
        }
        double x = (double)mant / POW10[dot < 0 ? 0 : digits - dot];
        if (values_push(out, neg ? -x : x) < 0) return -1;
    }
    return 1;
}

/* The run of numbers starting at p in one pass: its end (number_run's) and, on the way, its plain decimals
 * appended to out (plain_run's numbers and rules; kept only when the whole run is plain, *plain says so).
 * Returns -1 where number_run would (no number starts at p), and -2, with nothing kept, when the run holds
 * an exponent or a 1.#IND-style value or a name is glued on: then number_run and plain_run decide, as they
 * backtrack.  -3 on memory failure. */
static Py_ssize_t fused_run(const unsigned char *d, Py_ssize_t p, Py_ssize_t end, Values *out, int *plain) {
    Py_ssize_t i = p;
    if (i < end && (d[i] == '-' || d[i] == '+')) i++;
    if (i < end && d[i] == '.') i++;
    if (i >= end || !(cls[d[i]] & C_DIGIT)) return -1;
    Py_ssize_t mark = out->n;
    int ok = 1;
    i = p;
    while (i < end) {
        unsigned char k = cls[d[i]];
        if (k & C_NUMSEP) {
            i++;
            continue;
        }
        if (!(k & C_RUN)) break;
        /* a number: [-] digits, at most one '.', then a separator or the run's end */
        int neg = d[i] == '-';
        if (neg) i++;
        /* the digits before and after the point in two tight loops; the mantissa is used only when there
         * are at most 15 digits in all (past that it may wrap, and the number is not plain) */
        uint64_t mant = 0;
        unsigned v;
        Py_ssize_t from = i, digits, dot = -1;
        while (i < end && (v = (unsigned)d[i] - '0') < 10) {
            mant = mant * 10 + v;
            i++;
        }
        digits = i - from;
        if (i < end && d[i] == '.') {
            dot = digits;
            from = ++i;
            while (i < end && (v = (unsigned)d[i] - '0') < 10) {
                mant = mant * 10 + v;
                i++;
            }
            digits += i - from;
        }
        if (digits < 1 || digits > 15 || (i < end && (cls[d[i]] & C_RUN) && !(cls[d[i]] & C_NUMSEP))) {
            ok = 0; /* not plain: the rest of the run only needs its end */
            while (i < end && (cls[d[i]] & C_RUN)) i++;
            break;
        }
        double x = (double)mant / POW10[dot < 0 ? 0 : digits - dot];
        if (values_push(out, neg ? -x : x) < 0) return -3;
    }
    if (i < end && (cls[d[i]] & C_NOTAFTER)) {
        /* a name follows: the run ends before its last byte when that is a separator (the usual
         * "...;\n Name"), whose number was finished there; an exponent or 1.#IND may continue the
         * run, and anything else backtracks further */
        unsigned char c = d[i];
        if (c == 'e' || c == 'E' || c == '#' || !(cls[d[i - 1]] & C_NUMSEP)) {
            out->n = mark;
            return -2;
        }
        i--;
    }
    if (!ok) out->n = mark;
    *plain = ok;
    return i;
}

static PyObject *decode(const char *s, Py_ssize_t n) {
    PyObject *u = PyUnicode_DecodeUTF8(s, n, "strict");
    if (u == NULL && PyErr_ExceptionMatches(PyExc_UnicodeDecodeError)) {
        PyErr_Clear();
        u = PyUnicode_DecodeLatin1(s, n, "strict");
    }
    return u;
}

static int is_template(const unsigned char *s, Py_ssize_t n) {
    static const char word[] = "template";
    if (n != 8) return 0;
    for (int k = 0; k < 8; k++) {
        unsigned char c = s[k];
        if (c >= 'A' && c <= 'Z') c = (unsigned char)(c - 'A' + 'a');
        if (c != (unsigned char)word[k]) return 0;
    }
    return 1;
}

typedef struct {
    PyObject *kinds, *values, *offsets, *ranges;
    Values every;
} Out;

/* Append one token; steals ``value`` (NULL = None). */
static int emit(Out *o, int kind, PyObject *value, Py_ssize_t offset) {
    PyObject *k = PyLong_FromLong(kind), *off = PyLong_FromSsize_t(offset);
    if (value == NULL) value = Py_NewRef(Py_None);
    int bad = k == NULL || off == NULL || PyList_Append(o->kinds, k) < 0 || PyList_Append(o->values, value) < 0 ||
              PyList_Append(o->offsets, off) < 0;
    Py_XDECREF(k);
    Py_XDECREF(off);
    Py_DECREF(value);
    return bad ? -1 : 0;
}

/* A NUMS token for the run d[s:e]; its plain decimals, when ``plain`` says they were appended to
 * o->every from ``lo`` on, get their slice in o->ranges. */
static int emit_numbers(Out *o, Py_ssize_t s, Py_ssize_t e, int plain, Py_ssize_t lo) {
    if (plain) {
        PyObject *key = PyLong_FromSsize_t(s), *slice = Py_BuildValue("(nn)", lo, o->every.n);
        int bad = key == NULL || slice == NULL || PyDict_SetItem(o->ranges, key, slice) < 0;
        Py_XDECREF(key);
        Py_XDECREF(slice);
        if (bad) return -1;
    }
    PyObject *span = Py_BuildValue("(nn)", s, e);
    return span == NULL ? -1 : emit(o, NUMS, span, s);
}

static PyObject *fail(Py_ssize_t offset, int code, Py_ssize_t length) {
    return Py_BuildValue("(Onin)", Py_None, offset, code, length);
}

static PyObject *scan(const unsigned char *d, Py_ssize_t n, Out *o) {
    Py_ssize_t end = n;
    while (end > 0 && (cls[d[end - 1]] & C_SEP)) end--;
    Py_ssize_t p = 0;
    while (p < end) {
        while (cls[d[p]] & C_SEP) p++; /* end is not a separator: stops there at the latest */
        unsigned char c = d[p];
        Py_ssize_t q = -1, lo = o->every.n;
        int plain = 0;
        if (c == '-' || c == '+' || c == '.' || (cls[c] & C_DIGIT)) {
            q = fused_run(d, p, end, &o->every, &plain);
            if (q == -2) { /* the rare run that needs backtracking: the two-step reference */
                q = number_run(d, p, end);
                if (q >= 0) plain = plain_run(d, p, q, &o->every);
            }
            if (q == -3 || plain < 0) {
                PyErr_NoMemory();
                return NULL;
            }
        }
        if (q >= 0) {
            if (emit_numbers(o, p, q, plain, lo) < 0) return NULL;
            p = q;
        } else if (c == '#' || (c == '/' && p + 1 < end && d[p + 1] == '/')) {
            const unsigned char *nl = memchr(d + p, '\n', (size_t)(end - p));
            p = nl ? (Py_ssize_t)(nl - d) : end;
        } else if (c == '"') {
            const unsigned char *close = memchr(d + p + 1, '"', (size_t)(end - p - 1));
            if (close == NULL) return fail(p, ERR_STRING_OPEN, 0);
            q = (Py_ssize_t)(close - d);
            if (q - p - 1 > MAX_NAME_BYTES) return fail(p, ERR_STRING_LONG, q - p - 1);
            if (emit(o, STRING, decode((const char *)d + p + 1, q - p - 1), p) < 0) return NULL;
            p = q + 1;
        } else if (c == '{' || c == '}') {
            if (emit(o, c == '{' ? OPEN : CLOSE, NULL, p) < 0) return NULL;
            p++;
        } else if (c == '<') {
            for (q = p + 1; q < end && d[q] != '>' && d[q] != '\n'; q++) {
            }
            if (q >= end || d[q] != '>') return fail(p, ERR_GUID_OPEN, 0);
            if (emit(o, GUID, decode((const char *)d + p + 1, q - p - 1), p) < 0) return NULL;
            p = q + 1;
        } else if (c == '[' || c == ']' || c == '(' || c == ')' || c == '>') {
            if (emit(o, PUNCT, PyUnicode_FromStringAndSize((const char *)d + p, 1), p) < 0) return NULL;
            p++;
        } else {
            for (q = p + 1; q < end && !(cls[d[q]] & C_WORDSTOP); q++) {
            }
            if (q - p > MAX_NAME_BYTES) return fail(p, ERR_NAME, q - p);
            int kind = is_template(d + p, q - p) ? TEMPLATE : WORD;
            if (emit(o, kind, decode((const char *)d + p, q - p), p) < 0) return NULL;
            p = q;
        }
    }
    PyObject *every = values_take(&o->every);
    if (every == NULL) return NULL;
    PyObject *result = PyTuple_Pack(5, o->kinds, o->values, o->offsets, every, o->ranges);
    Py_DECREF(every);
    return result;
}

static PyObject *tokenize(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) < 0) return NULL;
    Out o = {PyList_New(0), PyList_New(0), PyList_New(0), PyDict_New(), {NULL, NULL, 0, 0, view.len / 4 + 16}};
    PyObject *result = NULL;
    if (o.kinds && o.values && o.offsets && o.ranges) result = scan((const unsigned char *)view.buf, view.len, &o);
    Py_XDECREF(o.every.bytes);
    Py_XDECREF(o.kinds);
    Py_XDECREF(o.values);
    Py_XDECREF(o.offsets);
    Py_XDECREF(o.ranges);
    PyBuffer_Release(&view);
    return result;
}

/* ---- objects(kinds, values, offsets, XObject, max_depth): parser.parse_objects' usual path ----
 *
 * The tree of data objects of a token stream, built as parser.parse_objects builds it, or None
 * wherever that function would do anything else than the plain steps below (an error, a name
 * made of digits, nesting past max_depth): then the Python function runs and decides.  XObject
 * instances are made with the type's allocator and their seven fields set by name (the
 * dataclass has no __post_init__). */

static PyObject *S_template, *S_name, *S_offset, *S_nums, *S_strings, *S_refs, *S_children, *S_empty;

static PyObject *new_object(PyTypeObject *cls, PyObject *template, PyObject *name, PyObject *offset) {
    PyObject *obj = cls->tp_alloc(cls, 0);
    if (obj == NULL) return NULL;
    PyObject *lists[4] = {PyList_New(0), PyList_New(0), PyList_New(0), PyList_New(0)};
    PyObject *names[4] = {S_nums, S_strings, S_refs, S_children};
    int bad = PyObject_SetAttr(obj, S_template, template) < 0 || PyObject_SetAttr(obj, S_name, name) < 0 ||
              PyObject_SetAttr(obj, S_offset, offset) < 0;
    for (int k = 0; k < 4; k++) {
        bad = bad || lists[k] == NULL || PyObject_SetAttr(obj, names[k], lists[k]) < 0;
        Py_XDECREF(lists[k]);
    }
    if (bad) {
        Py_DECREF(obj);
        return NULL;
    }
    return obj;
}

/* the list attribute ``attr`` of obj (a borrowed-like new reference the caller drops) */
static PyObject *member(PyObject *obj, PyObject *attr) { return PyObject_GetAttr(obj, attr); }

static PyObject *objects(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *kinds, *values, *offsets, *clsobj;
    Py_ssize_t max_depth;
    if (!PyArg_ParseTuple(args, "O!O!O!O!n", &PyList_Type, &kinds, &PyList_Type, &values, &PyList_Type, &offsets,
                          &PyType_Type, &clsobj, &max_depth))
        return NULL;
    PyTypeObject *cls = (PyTypeObject *)clsobj;
    Py_ssize_t n = PyList_GET_SIZE(kinds);
    if (PyList_GET_SIZE(values) != n || PyList_GET_SIZE(offsets) != n) Py_RETURN_NONE;
    int *kind = (int *)malloc((size_t)(n + 1) * sizeof(int));
    if (kind == NULL) return PyErr_NoMemory();
    for (Py_ssize_t i = 0; i < n; i++) {
        long k = PyLong_AsLong(PyList_GET_ITEM(kinds, i));
        if (k == -1 && PyErr_Occurred()) {
            free(kind);
            return NULL;
        }
        kind[i] = (int)k;
    }
    /* stack[d]: the object at depth d and its nums / strings / children lists (new references) */
    Py_ssize_t cap = 64, depth = 0, templates = 0;
    PyObject **stack = (PyObject **)malloc((size_t)cap * 4 * sizeof(PyObject *));
    PyObject *top = PyList_New(0), *result = NULL;
    int fallback = 0;
    if (stack == NULL || top == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    stack[0] = NULL; /* the top level: only children */
    stack[1] = NULL;
    stack[2] = NULL;
    stack[3] = Py_NewRef(top);
    Py_ssize_t i = 0;
    while (i < n) {
        int k = kind[i];
        PyObject **cur = stack + 4 * depth;
        if (k == NUMS || k == STRING) {
            PyObject *into = k == NUMS ? cur[1] : cur[2];
            if (into == NULL) { /* numbers or strings at the top level: parse_objects keeps them on a dummy */
                fallback = 1;
                break;
            }
            if (PyList_Append(into, PyList_GET_ITEM(values, i)) < 0) goto done;
            i++;
        } else if (k == WORD) {
            PyObject *name;
            Py_ssize_t next;
            if (i + 2 < n && kind[i + 1] == WORD && kind[i + 2] == OPEN) {
                name = PyList_GET_ITEM(values, i + 1);
                next = i + 3;
            } else if (i + 1 < n && kind[i + 1] == OPEN) {
                name = S_empty;
                next = i + 2;
            } else {
                fallback = 1;
                break;
            }
            if (depth + 1 > max_depth) {
                fallback = 1;
                break;
            }
            PyObject *obj = new_object(cls, PyList_GET_ITEM(values, i), name, PyList_GET_ITEM(offsets, i));
            if (obj == NULL) goto done;
            if (PyList_Append(cur[3], obj) < 0) {
                Py_DECREF(obj);
                goto done;
            }
            if (depth + 1 >= cap) {
                PyObject **grown = (PyObject **)realloc(stack, (size_t)cap * 2 * 4 * sizeof(PyObject *));
                if (grown == NULL) {
                    Py_DECREF(obj);
                    PyErr_NoMemory();
                    goto done;
                }
                stack = grown;
                cap *= 2;
            }
            depth++;
            PyObject **at = stack + 4 * depth;
            at[0] = obj;
            at[1] = member(obj, S_nums);
            at[2] = member(obj, S_strings);
            at[3] = member(obj, S_children);
            if (at[1] == NULL || at[2] == NULL || at[3] == NULL) goto done;
            i = next;
        } else if (k == CLOSE) {
            if (depth == 0) {
                fallback = 1;
                break;
            }
            for (int m = 0; m < 4; m++) Py_XDECREF(cur[m]);
            depth--;
            i++;
        } else if (k == OPEN) {
            Py_ssize_t j = i + 1;
            PyObject *word = NULL, *guid = NULL;
            if (j < n && kind[j] == WORD) word = PyList_GET_ITEM(values, j++);
            if (j < n && kind[j] == GUID) guid = PyList_GET_ITEM(values, j++);
            int named = (word != NULL && PyUnicode_GET_LENGTH(word) > 0) || guid != NULL;
            if (!named || j >= n || kind[j] != CLOSE || cur[0] == NULL) { /* an error, or a reference at the top */
                fallback = 1;
                break;
            }
            PyObject *name = (word != NULL && PyUnicode_GET_LENGTH(word) > 0) ? Py_NewRef(word)
                                                                               : PyUnicode_FromFormat("<%U>", guid);
            if (name == NULL) goto done;
            PyObject *refs = member(cur[0], S_refs);
            PyObject *obj = refs == NULL ? NULL : new_object(cls, S_empty, name, PyList_GET_ITEM(offsets, i));
            int bad = obj == NULL || PyList_Append(refs, name) < 0 || PyList_Append(cur[3], obj) < 0;
            Py_XDECREF(refs);
            Py_XDECREF(obj);
            Py_DECREF(name);
            if (bad) goto done;
            i = j + 1;
        } else if (k == TEMPLATE) {
            Py_ssize_t j = i + 1, open = 0, closed = -1;
            for (; j < n; j++) {
                if (kind[j] == OPEN) {
                    open++;
                } else if (kind[j] == CLOSE) {
                    open--;
                    if (open <= 0) {
                        closed = open == 0 ? j : -1;
                        break;
                    }
                }
            }
            if (closed < 0) {
                fallback = 1;
                break;
            }
            i = closed + 1;
            templates++;
        } else {
            i++;
        }
    }
    if (!fallback && depth != 0) fallback = 1;
    if (fallback) {
        result = Py_NewRef(Py_None);
    } else {
        result = Py_BuildValue("(On)", top, templates);
    }
done:
    if (stack != NULL) {
        for (Py_ssize_t d = 0; d <= depth; d++)
            for (int m = 0; m < 4; m++) Py_XDECREF(stack[4 * d + m]);
        free(stack);
    }
    Py_XDECREF(top);
    free(kind);
    return result;
}

/* influences(v, j, w, joints, weights) -> 1, or 0 where the NumPy path must decide (nothing is promised then).
 * v, j: int64 (n,), w: float64 (n,) the (vertex, joint, weight) triples of a mesh in file order; joints int64 and
 * weights float64 (nv, k), C-contiguous and zero.  Each triple goes to its vertex's row, heaviest first, equal
 * weights in file order (convert.influences' lexsort((-w, v)) and rank).  Declines (returns 0) a vertex outside
 * 0..nv-1, one with more than k triples or one given the same joint twice (convert._weight_triples keeps the last
 * of those), so the work is at most 2 * n * k steps: linear for a bounded k. */
static PyObject *influences(PyObject *self, PyObject *args) {
    PyObject *ov, *oj, *ow, *oJ, *oW;
    if (!PyArg_ParseTuple(args, "OOOOO", &ov, &oj, &ow, &oJ, &oW)) return NULL;
    Py_buffer bv = {0}, bj = {0}, bw = {0}, bJ = {0}, bW = {0};
    PyObject *result = NULL;
    Py_ssize_t *fill = NULL;
    if (PyObject_GetBuffer(ov, &bv, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) goto done;
    if (PyObject_GetBuffer(oj, &bj, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) goto done;
    if (PyObject_GetBuffer(ow, &bw, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) goto done;
    if (PyObject_GetBuffer(oJ, &bJ, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0) goto done;
    if (PyObject_GetBuffer(oW, &bW, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0) goto done;
    Py_buffer *ints[] = {&bv, &bj, &bJ}, *reals[] = {&bw, &bW};
    for (int b = 0; b < 3; b++)
        if (ints[b]->itemsize != 8 || (ints[b]->format[0] != 'l' && ints[b]->format[0] != 'q') || ints[b]->format[1]) {
            result = PyLong_FromLong(0);
            goto done;
        }
    for (int b = 0; b < 2; b++)
        if (reals[b]->itemsize != 8 || reals[b]->format[0] != 'd' || reals[b]->format[1]) {
            result = PyLong_FromLong(0);
            goto done;
        }
    Py_ssize_t n = bv.len / 8, cells = bJ.len / 8;
    if (bj.len / 8 != n || bw.len / 8 != n || bW.len / 8 != cells || bJ.ndim != 2 || bW.ndim != 2 ||
        bJ.shape[0] != bW.shape[0] || bJ.shape[1] != bW.shape[1] || bJ.shape[1] < 1) {
        result = PyLong_FromLong(0);
        goto done;
    }
    Py_ssize_t nv = bJ.shape[0], k = bJ.shape[1];
    const int64_t *v = (const int64_t *)bv.buf, *j = (const int64_t *)bj.buf;
    const double *w = (const double *)bw.buf;
    int64_t *J = (int64_t *)bJ.buf;
    double *W = (double *)bW.buf;
    fill = (Py_ssize_t *)calloc((size_t)(nv > 0 ? nv : 1), sizeof(Py_ssize_t));
    if (fill == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    int ok = 1;
    for (Py_ssize_t i = 0; i < n; i++) {
        int64_t r = v[i];
        if (r < 0 || r >= nv || fill[r] >= k) {
            ok = 0;
            break;
        }
        int64_t *row_j = J + r * k;
        double *row_w = W + r * k;
        for (Py_ssize_t q = 0; q < fill[r]; q++)
            if (row_j[q] == j[i]) ok = 0; /* a (vertex, joint) pair given twice: the NumPy path keeps the last */
        if (!ok) break;
        Py_ssize_t p = fill[r]++;
        while (p > 0 && row_w[p - 1] < w[i]) { /* strictly lighter ones move right: ties keep file order */
            row_w[p] = row_w[p - 1];
            row_j[p] = row_j[p - 1];
            p--;
        }
        row_w[p] = w[i];
        row_j[p] = j[i];
    }
    result = PyLong_FromLong(ok);
done:
    free(fill);
    Py_buffer *all[] = {&bv, &bj, &bw, &bJ, &bW};
    for (int b = 0; b < 5; b++)
        if (all[b]->obj != NULL) PyBuffer_Release(all[b]);
    return result;
}

static PyMethodDef methods[] = {
    {"tokenize", tokenize, METH_O, "Tokens and plain numbers of a text .x body (see the module source)."},
    {"objects", objects, METH_VARARGS, "parser.parse_objects' tree on its usual path, or None (see the module source)."},
    {"influences", influences, METH_VARARGS, "Skin weights placed per vertex, heaviest first, or 0 (see the module source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_xtext", "Compiled text .x tokenizer (optional).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__xtext(void) {
    init_classes();
    const char *attrs[] = {"template", "name", "offset", "nums", "strings", "refs", "children", ""};
    PyObject **slots[] = {&S_template, &S_name, &S_offset, &S_nums, &S_strings, &S_refs, &S_children, &S_empty};
    for (int k = 0; k < 8; k++) {
        *slots[k] = PyUnicode_InternFromString(attrs[k]);
        if (*slots[k] == NULL) return NULL;
    }
    return PyModule_Create(&module);
}
