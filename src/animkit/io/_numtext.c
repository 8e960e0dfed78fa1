/* animkit.io._numtext: runs of plain decimal numbers in text -> float64 / int64 (optional, compiled).
 *
 *   decimals(text, comma, integer) -> bytearray of native float64 (int64 when ``integer``)
 *                                  -> None when the text is anything else
 *
 * ``text`` is a str or bytes.  Numbers are separated by runs of ASCII whitespace, or, with ``comma``,
 * by one comma with optional whitespace around it; blanks before the first and after the last are
 * allowed.  A float is ``[+-]?(D+(.D*)?|.D+)([eE][+-]?D+)?`` (D a digit), an integer ``[+-]?D+`` of
 * at most 18 digits.  Anything else (nan, inf, hex, words, empty entries, no number at all, a word
 * over 400 bytes) gives None, and the caller's NumPy / Python path, the reference, reads the text.
 *
 *
 *   md5_tokens(text) -> (kinds, starts, ends, values)  the tokens of an id Software text file (MD5)
 *                    -> None                           when the fast path cannot read it
 *
 * ``md5_tokens`` cuts ``text`` (bytes, or a str of one byte a character: offsets are then the str's
 * own) as animkit/io/md5/parse.py's ``tokenize`` does, the reference: ``//`` comments to the end of
 * the line dropped, quoted strings (quotes kept, closed on their line), ``( ) { }``, and words (runs
 * of anything else, ended by blanks, those four, a quote or ``//``).  kinds: bytes, one a token
 * (0 a word that is a plain decimal, 7 one that is a plain integer ``[+-]?D{1,9}``, 1 another word,
 * 2 a string, 3 ``(``, 4 ``)``, 5 ``{``, 6 ``}``); starts, ends: native int64 offsets; values (a
 * bytearray): native float64, the number of a kind-0 or 7 token, for a kind-1 word of at most 6
 * bytes those bytes as a base-256 number (first byte lowest; exact in a double), NaN for the others.
 * None for a string not closed on its line, a plain decimal past float64's range, and any byte
 * outside strings and comments that is a control character other than ASCII blanks or not ASCII
 * (the reference's ``str.split`` blanks include some of those): the caller's Python tokenizer reads
 * such a text.
 *
 * Floats are the correctly rounded value, as Python's float() and NumPy's parsers give it: up to 15
 * significant digits with a decimal exponent within +-22 by one exact multiplication or division
 * (both operands exact doubles, so one rounding), otherwise by PyOS_string_to_double.  Time and
 * memory are linear in the text.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#define MAX_WORD 400

static const double POW10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

static int is_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
static int is_digit(unsigned char c) { return c >= '0' && c <= '9'; }

/* One float starting at s[*i] (end n): 1 and *out on success, 0 when the word is not a plain decimal,
 * -1 with an exception set. */
static int read_float(const unsigned char *s, Py_ssize_t *i, Py_ssize_t n, double *out) {
    Py_ssize_t p = *i, start = p;
    int neg = 0;
    if (p < n && (s[p] == '+' || s[p] == '-')) neg = s[p++] == '-';
    uint64_t m = 0;
    int sig = 0, digits = 0, frac = 0;
    while (p < n && is_digit(s[p])) {
        if (m || s[p] != '0') { if (++sig <= 19) m = m * 10 + (uint64_t)(s[p] - '0'); }
        digits++;
        p++;
    }
    if (p < n && s[p] == '.') {
        p++;
        while (p < n && is_digit(s[p])) {
            if (m || s[p] != '0') { if (++sig <= 19) m = m * 10 + (uint64_t)(s[p] - '0'); }
            digits++;
            frac++;
            p++;
        }
    }
    if (digits == 0) return 0;
    long e = 0;
    if (p < n && (s[p] == 'e' || s[p] == 'E')) {
        p++;
        int eneg = 0;
        if (p < n && (s[p] == '+' || s[p] == '-')) eneg = s[p++] == '-';
        if (p >= n || !is_digit(s[p])) return 0;
        while (p < n && is_digit(s[p])) {
            if (e < 100000) e = e * 10 + (s[p] - '0');
            p++;
        }
        if (eneg) e = -e;
    }
    if (p - start > MAX_WORD) return 0;
    long e10 = e - frac;
    double v;
    if (sig <= 15 && e10 >= -22 && e10 <= 22) {
        v = (double)m;
        v = e10 >= 0 ? v * POW10[e10] : v / POW10[-e10];
        if (neg) v = -v;
    } else {
        char buf[MAX_WORD + 1];
        memcpy(buf, s + start, (size_t)(p - start));
        buf[p - start] = '\0';
        v = PyOS_string_to_double(buf, NULL, NULL);
        if (v == -1.0 && PyErr_Occurred()) return -1;
    }
    *out = v;
    *i = p;
    return 1;
}

static int read_int(const unsigned char *s, Py_ssize_t *i, Py_ssize_t n, int64_t *out) {
    Py_ssize_t p = *i;
    int neg = 0;
    if (p < n && (s[p] == '+' || s[p] == '-')) neg = s[p++] == '-';
    int64_t v = 0;
    int digits = 0;
    while (p < n && is_digit(s[p])) {
        if (++digits > 18) return 0;
        v = v * 10 + (s[p] - '0');
        p++;
    }
    if (digits == 0) return 0;
    *out = neg ? -v : v;
    *i = p;
    return 1;
}

/* The bytes of a str-or-bytes argument of ``name``: 1 with s, n; -1 with a TypeError (or the UTF-8
 * encoder's error).  A str is read as UTF-8, or with ``one_byte`` as its own one-byte characters (offsets
 * are then the str's), 0 for a str of wider characters. */
static int text_bytes(PyObject *text, const char *name, int one_byte, const unsigned char **s, Py_ssize_t *n) {
    if (PyUnicode_Check(text)) {
        if (!one_byte) {
            *s = (const unsigned char *)PyUnicode_AsUTF8AndSize(text, n);
            return *s ? 1 : -1;
        }
        if (PyUnicode_KIND(text) != PyUnicode_1BYTE_KIND) return 0;
        *s = PyUnicode_1BYTE_DATA(text);
        *n = PyUnicode_GET_LENGTH(text);
        return 1;
    }
    if (PyBytes_Check(text)) {
        *s = (const unsigned char *)PyBytes_AS_STRING(text);
        *n = PyBytes_GET_SIZE(text);
        return 1;
    }
    PyErr_Format(PyExc_TypeError, "%s: text must be str or bytes", name);
    return -1;
}

static PyObject *decimals(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *text;
    int comma, integer;
    if (!PyArg_ParseTuple(args, "Opp", &text, &comma, &integer)) return NULL;
    const unsigned char *s;
    Py_ssize_t n;
    if (text_bytes(text, "decimals", 0, &s, &n) < 0) return NULL;
    /* every number takes a byte and every separator one: at most n / 2 + 1 numbers */
    Py_ssize_t cap = n / 2 + 1;
    PyObject *out = PyByteArray_FromStringAndSize(NULL, cap * 8);
    if (!out) return NULL;
    char *buf = PyByteArray_AS_STRING(out);
    Py_ssize_t i = 0, count = 0;
    while (i < n && is_space(s[i])) i++;
    if (i == n) goto other;  /* no number at all */
    for (;;) {
        int got;
        if (integer) {
            int64_t v;
            got = read_int(s, &i, n, &v);
            if (got == 1) memcpy(buf + 8 * count, &v, 8);
        } else {
            double v;
            got = read_float(s, &i, n, &v);
            if (got == 1) memcpy(buf + 8 * count, &v, 8);
        }
        if (got < 0) { Py_DECREF(out); return NULL; }
        if (got == 0) goto other;
        count++;
        Py_ssize_t before = i;
        while (i < n && is_space(s[i])) i++;
        if (i == n) break;
        if (comma) {
            if (s[i] != ',') goto other;
            i++;
            while (i < n && is_space(s[i])) i++;
        } else if (i == before) {
            goto other;  /* a number runs into another character */
        }
    }
    if (PyByteArray_Resize(out, count * 8) < 0) { Py_DECREF(out); return NULL; }
    return out;
other:
    Py_DECREF(out);
    Py_RETURN_NONE;
}


enum { T_NUMBER, T_WORD, T_STRING, T_LPAREN, T_RPAREN, T_LBRACE, T_RBRACE, T_INTEGER };

/* Byte classes of md5_tokens: STOP ends a word (a blank, ( ) { } or a quote; '/' when a second follows),
 * SPACE a blank, BAD a byte it leaves to the reference outside strings and comments. */
enum { C_STOP = 1, C_SPACE = 2, C_BAD = 4, C_SLASH = 8 };
static unsigned char md5_class[256];

static void md5_classes(void) {
    for (int c = 0; c < 256; c++) md5_class[c] = (c < 0x20 || c >= 0x7f) ? C_BAD : 0;
    const char *spaces = " \t\n\r\f\v";
    for (const char *q = spaces; *q; q++) md5_class[(unsigned char)*q] = C_STOP | C_SPACE;
    const char *stops = "(){}\"";
    for (const char *q = stops; *q; q++) md5_class[(unsigned char)*q] = C_STOP;
    md5_class['/'] = C_SLASH;
}

/* Whether a word ends before s[i] (i < n): a blank, ( ) { }, a quote or a comment. */
static inline int word_stop(const unsigned char *s, Py_ssize_t i, Py_ssize_t n) {
    unsigned char k = md5_class[s[i]];
    return (k & C_STOP) || ((k & C_SLASH) && i + 1 < n && s[i + 1] == '/');
}

/* The usual number of an MD5 file, [-+]?D+(.D*)? of at most 15 digits ended by a word stop, at s[*i]: 1 with
 * its value (m / 10^frac with m and the power exact: one rounding, the value read_float gives) and whether
 * it is a plain integer of at most 9 digits; 0 for anything else (read_float decides). */
static inline int quick_number(const unsigned char *s, Py_ssize_t *i, Py_ssize_t n, double *out, int *integer) {
    Py_ssize_t p = *i;
    int neg = 0;
    if (p < n && (s[p] == '+' || s[p] == '-')) neg = s[p++] == '-';
    uint64_t m = 0;
    int digits = 0, frac = -1;
    for (; p < n; p++) {
        unsigned d = (unsigned)s[p] - '0';
        if (d < 10) {
            m = m * 10 + d;
            digits++;
            if (frac >= 0) frac++;
        } else if (s[p] == '.' && frac < 0) {
            frac = 0;
        } else {
            break;
        }
    }
    if (digits == 0 || digits > 15 || (p < n && !word_stop(s, p, n))) return 0;
    double v = frac > 0 ? (double)m / POW10[frac] : (double)m;
    *out = neg ? -v : v;
    *integer = frac < 0 && digits <= 9;
    *i = p;
    return 1;
}

typedef struct {
    char *kinds;
    int64_t *starts, *ends;
    double *values;
    Py_ssize_t count, cap;
} TokenBuf;

static void token_buf_free(TokenBuf *b) {
    PyMem_Free(b->kinds);
    PyMem_Free(b->starts);
    PyMem_Free(b->ends);
    PyMem_Free(b->values);
}

/* Room for ``cap`` tokens (the arrays grown by realloc, from NULL the first time); -1 with MemoryError, the
 * arrays kept for token_buf_free. */
static int token_reserve(TokenBuf *b, Py_ssize_t cap) {
    if ((size_t)cap > PY_SSIZE_T_MAX / 8) { PyErr_NoMemory(); return -1; }
    char *k = PyMem_Realloc(b->kinds, (size_t)cap);
    if (k) b->kinds = k;
    int64_t *st = k ? PyMem_Realloc(b->starts, (size_t)cap * 8) : NULL;
    if (st) b->starts = st;
    int64_t *en = st ? PyMem_Realloc(b->ends, (size_t)cap * 8) : NULL;
    if (en) b->ends = en;
    double *v = en ? PyMem_Realloc(b->values, (size_t)cap * 8) : NULL;
    if (!v) { PyErr_NoMemory(); return -1; }
    b->values = v;
    b->cap = cap;
    return 0;
}

static inline int token_push(TokenBuf *b, char kind, Py_ssize_t start, Py_ssize_t end, double value) {
    if (b->count == b->cap && token_reserve(b, b->cap ? 2 * b->cap : 1024) < 0) return -1;
    b->kinds[b->count] = kind;
    b->starts[b->count] = start;
    b->ends[b->count] = end;
    b->values[b->count] = value;
    b->count++;
    return 0;
}

static PyObject *md5_tokens(PyObject *self, PyObject *text) {
    (void)self;
    const unsigned char *s;
    Py_ssize_t n;
    int got_text = text_bytes(text, "md5_tokens", 1, &s, &n);
    if (got_text < 0) return NULL;
    if (got_text == 0) Py_RETURN_NONE;
    TokenBuf b = {0};
    /* a token every 5 bytes or so (Bob's files): one allocation, grown by doubling */
    if (n / 5 > 0 && token_reserve(&b, n / 5) < 0) { token_buf_free(&b); return NULL; }
    Py_ssize_t i = 0;
    while (i < n) {
        unsigned char c = s[i];
        if (md5_class[c] & C_SPACE) { i++; continue; }
        int got = 0;
        switch (c) {
        case '(': got = token_push(&b, T_LPAREN, i, i + 1, Py_NAN); i++; break;
        case ')': got = token_push(&b, T_RPAREN, i, i + 1, Py_NAN); i++; break;
        case '{': got = token_push(&b, T_LBRACE, i, i + 1, Py_NAN); i++; break;
        case '}': got = token_push(&b, T_RBRACE, i, i + 1, Py_NAN); i++; break;
        case '"': {
            Py_ssize_t close = i + 1;
            while (close < n && s[close] != '"' && s[close] != '\n') close++;
            if (close >= n || s[close] != '"') goto other;  /* not closed on its line */
            got = token_push(&b, T_STRING, i, close + 1, Py_NAN);
            i = close + 1;
            break;
        }
        default:
            if (c == '/' && i + 1 < n && s[i + 1] == '/') {  /* a comment, to the end of its line */
                while (i < n && s[i] != '\n') i++;
                continue;
            }
            if (c < 0x20 || c >= 0x7f) goto other;
            Py_ssize_t start = i, p = i;
            double v = Py_NAN;
            int quick_int = 0;
            if (quick_number(s, &p, n, &v, &quick_int)) {
                got = token_push(&b, quick_int ? T_INTEGER : T_NUMBER, start, p, v);
                i = p;
                break;
            }
            int plain = read_float(s, &p, n, &v);  /* the usual word: a number, then a word stop */
            if (plain < 0) { token_buf_free(&b); return NULL; }
            if (plain == 1 && (p == n || word_stop(s, p, n))) {
                if (!isfinite(v)) goto other;
                Py_ssize_t digits = start, stop = p;
                if (s[digits] == '+' || s[digits] == '-') digits++;
                while (digits < stop && is_digit(s[digits])) digits++;
                int integer = digits == stop && stop - start - (s[start] == '+' || s[start] == '-') <= 9;
                got = token_push(&b, integer ? T_INTEGER : T_NUMBER, start, p, v);
                i = p;
                break;
            }
            while (i < n && !word_stop(s, i, n)) {
                if (s[i] < 0x20 || s[i] >= 0x7f) goto other;
                i++;
            }
            double code = Py_NAN;  /* a short word's bytes, for the caller to compare with a literal */
            if (i - start <= 6) {
                code = 0;
                for (Py_ssize_t k = i; k-- > start;) code = code * 256 + s[k];
            }
            got = token_push(&b, T_WORD, start, i, code);
        }
        if (got < 0) { token_buf_free(&b); return NULL; }
    }
    static const char none[1] = "";  /* no token: y# needs a pointer */
    PyObject *values = PyByteArray_FromStringAndSize(b.count ? (const char *)b.values : none, b.count * 8);
    PyObject *out = !values ? NULL
                    : b.count == 0 ? Py_BuildValue("(y#y#y#N)", none, 0, none, 0, none, 0, values)
                    : Py_BuildValue("(y#y#y#N)", b.kinds, b.count, (const char *)b.starts, b.count * 8,
                                    (const char *)b.ends, b.count * 8, values);
    token_buf_free(&b);
    return out;
other:
    token_buf_free(&b);
    Py_RETURN_NONE;
}

static PyObject *dae_strip(PyObject *self, PyObject *args);  /* COLLADA: at the end of the file */
static PyObject *dae_numbers(PyObject *self, PyObject *args);
static PyObject *xml_counts(PyObject *self, PyObject *data);

static PyMethodDef methods[] = {
    {"decimals", decimals, METH_VARARGS, "Plain decimal numbers of a text as float64 / int64 bytes, or None."},
    {"md5_tokens", md5_tokens, METH_O, "Tokens of an MD5 text as (kinds, starts, ends, values) bytes, or None."},
    {"dae_strip", dae_strip, METH_VARARGS, "A COLLADA document with its long number runs cut out, and where they were."},
    {"dae_numbers", dae_numbers, METH_VARARGS, "decimals(data[start:end], False, integer), read in place."},
    {"xml_counts", xml_counts, METH_O, "(data.count(b'<'), b'</', b'=\"', b\"='\"): the counts of an XML tree's size."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_numtext", "Compiled plain-decimal number runs (optional).",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__numtext(void) {
    md5_classes();
    return PyModule_Create(&module);
}


/* -- COLLADA: number runs cut out before expat reads the document ---------------------------------------------
 *
 *   dae_strip(data, marker, min_run) -> (stripped, runs)  or  None
 *
 * ``data``: the bytes of an XML document in an ASCII-compatible encoding with no DOCTYPE (the caller checks both).
 * A light lexer walks its markup (comments, CDATA sections, processing instructions, end tags, start tags with
 * their quoted attribute values) and, in the content of a start tag named float_array, int_array, p, v or vcount
 * (no prefix, not empty-element), finds a run of number bytes ``[0-9+-.eE]`` and XML blanks that reaches that
 * element's end tag (``</name>``, blanks allowed before ``>``) and is at least ``min_run`` bytes long.  In
 * ``stripped`` each such run is replaced by ``marker`` followed by the run's number (0, 1, ...) in decimal, and every
 * default namespace declaration (an attribute ``xmlns``) is left out; ``runs``: native int64 (start, end) offsets of
 * the runs in ``data``, two a run.  Expat then reads ``stripped`` into the same tree as ``data`` less the runs'
 * text (a run holds no markup and no reference: its text is its bytes, line ends normalized) and with no namespace
 * on any tag (no tag has a prefix, and no default namespace is declared any more).
 *
 * None (the caller reads ``data`` as it is) where the lexer would have to guess: a tag name with a prefix (``:``),
 * markup not closed, ``<!`` other than a comment or CDATA section, an attribute without ``=`` and a quoted value,
 * a default namespace declared twice in a tag or to a value other than printable ASCII without ``<`` or ``&`` (or to
 * the xml / xmlns namespaces: expat's errors), ``marker`` shorter than 1 byte or ``min_run`` too short for the
 * marker and a number (the output would grow).
 * A document the lexer takes wrongly for well-formed makes expat fail on ``stripped``; the caller then reads
 * ``data``, and expat's error on it is the one reported.  Time linear in ``data``: every byte is passed once. */

static unsigned char dae_number_bytes[256];  /* [0-9+-.eE] and XML blanks: 1 */

static void dae_tables(void) {
    if (dae_number_bytes['0']) return;
    for (const char *c = "0123456789+-.eE \t\n\r"; *c; c++) dae_number_bytes[(unsigned char)*c] = 1;
}

static int dae_blank(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/* Whether a tag name (s, len) is one whose number text is cut out. */
static int dae_number_tag(const unsigned char *s, Py_ssize_t len) {
    static const char *names[] = {"float_array", "int_array", "p", "v", "vcount"};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        size_t l = strlen(names[k]);
        if ((size_t)len == l && memcmp(s, names[k], l) == 0) return 1;
    }
    return 0;
}

/* Whether a default namespace declaration's value is one expat accepts, whatever else the document holds (printable
 * ASCII, no markup or reference, not the xml / xmlns namespaces), so that leaving it out hides no error of it. */
static int dae_plain_uri(const unsigned char *v, Py_ssize_t len) {
    for (Py_ssize_t k = 0; k < len; k++)
        if (v[k] < 0x20 || v[k] > 0x7e || v[k] == '<' || v[k] == '&') return 0;
    static const char *reserved[] = {"http://www.w3.org/XML/1998/namespace", "http://www.w3.org/2000/xmlns/"};
    for (size_t k = 0; k < 2; k++)
        if ((size_t)len == strlen(reserved[k]) && memcmp(v, reserved[k], (size_t)len) == 0) return 0;
    return 1;
}

static const unsigned char *dae_find(const unsigned char *s, Py_ssize_t from, Py_ssize_t n, const char *what) {
    size_t w = strlen(what);
    if (from > n || (size_t)(n - from) < w) return NULL;
    const unsigned char *end = s + n - w;
    for (const unsigned char *p = s + from; p <= end;) {
        p = memchr(p, what[0], (size_t)(end - p) + 1);
        if (!p) return NULL;
        if (memcmp(p, what, w) == 0) return p;
        p++;
    }
    return NULL;
}

static PyObject *dae_strip(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer data, marker;
    Py_ssize_t min_run;
    if (!PyArg_ParseTuple(args, "y*y*n", &data, &marker, &min_run)) return NULL;
    const unsigned char *s = data.buf, *mk = marker.buf;
    Py_ssize_t n = data.len, mlen = marker.len;
    PyObject *result = NULL, *out = NULL;
    int64_t *runs = NULL;
    Py_ssize_t nruns = 0, cap = 0, w = 0, copied = 0;  /* w: bytes written; copied: data consumed */
    if (mlen < 1 || min_run < mlen + 20) goto other;
    dae_tables();
    out = PyBytes_FromStringAndSize(NULL, n);
    if (!out) goto done;
    unsigned char *o = (unsigned char *)PyBytes_AS_STRING(out);
#define DAE_COPY(upto) do { memcpy(o + w, s + copied, (size_t)((upto) - copied)); w += (upto) - copied; copied = (upto); } while (0)
    Py_ssize_t i = 0;
    for (;;) {
        const unsigned char *lt = i < n ? memchr(s + i, '<', (size_t)(n - i)) : NULL;
        if (!lt) break;
        i = lt - s;
        const unsigned char *close;
        if (i + 1 < n && s[i + 1] == '?') {
            if (!(close = dae_find(s, i + 2, n, "?>"))) goto other;
            i = close - s + 2;
            continue;
        }
        if (i + 1 < n && s[i + 1] == '!') {
            if (i + 4 <= n && memcmp(s + i, "<!--", 4) == 0) {
                if (!(close = dae_find(s, i + 4, n, "-->"))) goto other;
                i = close - s + 3;
            } else if (i + 9 <= n && memcmp(s + i, "<![CDATA[", 9) == 0) {
                if (!(close = dae_find(s, i + 9, n, "]]>"))) goto other;
                i = close - s + 3;
            } else {
                goto other;
            }
            continue;
        }
        if (i + 1 < n && s[i + 1] == '/') {
            const unsigned char *gt = memchr(s + i, '>', (size_t)(n - i));
            if (!gt) goto other;
            i = gt - s + 1;
            continue;
        }
        /* a start tag: its name, its attributes, then > or /> */
        Py_ssize_t name = i + 1, p = name;
        while (p < n && !dae_blank(s[p]) && s[p] != '>' && s[p] != '/' && s[p] != '<') {
            if (s[p] == ':') goto other;
            p++;
        }
        Py_ssize_t name_len = p - name;
        if (name_len == 0) goto other;
        int xmlns = 0;  /* default namespace declarations of the tag */
        for (;;) {
            Py_ssize_t before = p;  /* the blanks before an attribute go with it */
            while (p < n && dae_blank(s[p])) p++;
            if (p >= n) goto other;
            if (s[p] == '>' || s[p] == '/') break;
            if (p == before) goto other;
            Py_ssize_t attr = p;
            while (p < n && !dae_blank(s[p]) && s[p] != '=' && s[p] != '>' && s[p] != '/' && s[p] != '<') p++;
            Py_ssize_t attr_len = p - attr;
            while (p < n && dae_blank(s[p])) p++;
            if (p >= n || s[p] != '=' || attr_len == 0) goto other;
            p++;
            while (p < n && dae_blank(s[p])) p++;
            if (p >= n || (s[p] != '"' && s[p] != '\'')) goto other;
            const unsigned char *q = memchr(s + p + 1, s[p], (size_t)(n - p - 1));
            if (!q) goto other;
            Py_ssize_t value = p + 1, value_end = q - s;
            p = value_end + 1;
            if (attr_len == 5 && memcmp(s + attr, "xmlns", 5) == 0) {  /* left out, where expat surely accepts it */
                if (xmlns++ || !dae_plain_uri(s + value, value_end - value)) goto other;
                DAE_COPY(before);
                copied = p;
            }
        }
        if (s[p] == '/') {  /* an empty element */
            if (p + 1 >= n || s[p + 1] != '>') goto other;
            i = p + 2;
            continue;
        }
        i = p + 1;  /* after the > */
        if (!dae_number_tag(s + name, name_len)) continue;
        Py_ssize_t end = i;
        while (end + 4 <= n && dae_number_bytes[s[end]] & dae_number_bytes[s[end + 1]] & dae_number_bytes[s[end + 2]] &
               dae_number_bytes[s[end + 3]])
            end += 4;
        while (end < n && dae_number_bytes[s[end]]) end++;
        if (end - i < min_run || end + 2 + name_len >= n || s[end] != '<' || s[end + 1] != '/' ||
            memcmp(s + end + 2, s + name, (size_t)name_len) != 0)
            continue;
        Py_ssize_t gt = end + 2 + name_len;
        while (gt < n && dae_blank(s[gt])) gt++;
        if (gt >= n || s[gt] != '>') continue;
        if (nruns == cap) {
            Py_ssize_t grown = cap ? 2 * cap : 64;
            int64_t *more = PyMem_Realloc(runs, (size_t)grown * 2 * sizeof(int64_t));
            if (!more) { PyErr_NoMemory(); goto done; }
            runs = more;
            cap = grown;
        }
        runs[2 * nruns] = i;
        runs[2 * nruns + 1] = end;
        DAE_COPY(i);
        memcpy(o + w, mk, (size_t)mlen);  /* the marker and the number fit in the run (min_run) */
        w += mlen;
        w += sprintf((char *)o + w, "%zd", nruns);
        nruns++;
        copied = end;
        i = gt + 1;
    }
    DAE_COPY(n);
#undef DAE_COPY
    if (_PyBytes_Resize(&out, w) < 0) goto done;  /* (frees out on failure) */
    static const char none[1] = "";
    result = Py_BuildValue("(Oy#)", out, nruns ? (const char *)runs : none, nruns * 2 * (Py_ssize_t)sizeof(int64_t));
    goto done;
other:
    result = Py_None;
    Py_INCREF(result);
done:
    Py_XDECREF(out);
    PyMem_Free(runs);
    PyBuffer_Release(&data);
    PyBuffer_Release(&marker);
    return result;
}


/*   dae_numbers(data, start, end, integer) -> bytearray or None: exactly ``decimals(data[start:end], False, integer)``
 *
 * (a number run ``dae_strip`` found), read in place and faster: a float of at most 19 digits whose digits make an
 * integer m <= 2**53 and whose decimal exponent (less its fraction digits) is within +-22 is read in one loop as
 * m times or over that power of ten (both exact doubles: one correctly rounded operation, so the value read_float
 * gives, by the same operation or PyOS_string_to_double, correctly rounded too), any other word by ``read_float`` /
 * ``read_int`` themselves. */

static unsigned char dae_space[256];

static PyObject *dae_numbers(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer data;
    Py_ssize_t start, end;
    int integer;
    if (!PyArg_ParseTuple(args, "y*nnp", &data, &start, &end, &integer)) return NULL;
    PyObject *out = NULL;
    if (start < 0 || end > data.len || start > end) {
        PyErr_SetString(PyExc_ValueError, "dae_numbers: the range is outside the data");
        goto done;
    }
    if (!dae_space[' ']) dae_space[' '] = dae_space['\t'] = dae_space['\n'] = dae_space['\r'] = dae_space['\f'] =
        dae_space['\v'] = 1;  /* is_space's blanks */
    const unsigned char *s = (const unsigned char *)data.buf;
    Py_ssize_t n = end, i = start;
    Py_ssize_t cap = (n - i) / 2 + 1;
    out = PyByteArray_FromStringAndSize(NULL, cap * 8);
    if (!out) goto done;
    char *buf = PyByteArray_AS_STRING(out);
    Py_ssize_t count = 0;
    while (i < n && dae_space[s[i]]) i++;
    if (i == n) goto other;
    for (;;) {
        Py_ssize_t p = i;
        int got = 0;
        if (integer) {
            int64_t v;
            got = read_int(s, &p, n, &v);
            if (got == 1) memcpy(buf + 8 * count, &v, 8);
        } else {
            int neg = 0;
            if (s[p] == '-' || s[p] == '+') neg = s[p++] == '-';
            uint64_t m = 0;
            int digits = 0, frac = 0, plain = 1;
            unsigned d;
            while (p < n && (d = (unsigned)s[p] - '0') < 10) { m = m * 10 + d; digits++; p++; }
            if (p < n && s[p] == '.') {
                p++;
                while (p < n && (d = (unsigned)s[p] - '0') < 10) { m = m * 10 + d; digits++; frac++; p++; }
            }
            long e = 0;
            if (p < n && (s[p] == 'e' || s[p] == 'E')) {
                p++;
                int eneg = 0;
                if (p < n && (s[p] == '+' || s[p] == '-')) eneg = s[p++] == '-';
                plain = p < n && is_digit(s[p]);
                while (p < n && (d = (unsigned)s[p] - '0') < 10) { if (e < 100000) e = e * 10 + d; p++; }
                if (eneg) e = -e;
            }
            long e10 = e - frac;
            /* m exact in a double (at most 19 digits, so no overflow, and at most 2**53) times or over an exact power
             * of ten: one correctly rounded operation, the value read_float's (the same operation, or the
             * correctly rounded PyOS_string_to_double) */
            if (plain && digits > 0 && digits <= 19 && m <= (UINT64_C(1) << 53) && e10 >= -22 && e10 <= 22 &&
                p - i <= MAX_WORD && (p == n || dae_space[s[p]])) {
                double v = (double)m;
                v = e10 >= 0 ? v * POW10[e10] : v / POW10[-e10];
                if (neg) v = -v;
                memcpy(buf + 8 * count, &v, 8);
                got = 1;
            } else {  /* more digits, a wider exponent, or not a number: read_float decides */
                double v;
                p = i;
                got = read_float(s, &p, n, &v);
                if (got == 1) memcpy(buf + 8 * count, &v, 8);
            }
        }
        if (got < 0) { Py_CLEAR(out); goto done; }
        if (got == 0) goto other;
        count++;
        i = p;
        Py_ssize_t before = i;
        while (i < n && dae_space[s[i]]) i++;
        if (i == n) break;
        if (i == before) goto other;  /* a number runs into another character */
    }
    if (PyByteArray_Resize(out, count * 8) < 0) Py_CLEAR(out);
    goto done;
other:
    Py_CLEAR(out);
    out = Py_None;
    Py_INCREF(out);
done:
    PyBuffer_Release(&data);
    return out;
}


/*   xml_counts(data) -> (data.count(b"<"), data.count(b"</"), data.count(b'="'), data.count(b"='"))
 *
 * (what collada/xmlsafe.py's tree_estimate counts), by memchr from one ``<`` or ``=`` to the next. */

static Py_ssize_t count_pairs(const unsigned char *s, Py_ssize_t n, unsigned char first, unsigned char a,
                              unsigned char b, Py_ssize_t *with_a, Py_ssize_t *with_b) {
    Py_ssize_t total = 0;
    *with_a = *with_b = 0;
    for (const unsigned char *p = s, *end = s + n; p < end; p++) {
        p = memchr(p, first, (size_t)(end - p));
        if (!p) break;
        total++;
        if (p + 1 < end) {
            *with_a += p[1] == a;
            *with_b += p[1] == b;
        }
    }
    return total;
}

static PyObject *xml_counts(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer data;
    if (PyObject_GetBuffer(arg, &data, PyBUF_SIMPLE) < 0) return NULL;
    Py_ssize_t closes, unused, dq, sq;
    Py_ssize_t lt = count_pairs(data.buf, data.len, '<', '/', '/', &closes, &unused);
    count_pairs(data.buf, data.len, '=', '"', '\'', &dq, &sq);
    PyBuffer_Release(&data);
    return Py_BuildValue("(nnnn)", lt, closes, dq, sq);
}
