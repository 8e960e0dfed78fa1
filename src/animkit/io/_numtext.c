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
 *   base64(text) -> bytes  the standard base64 ``text`` (str of ASCII characters, or bytes) decoded
 *                -> None   when it is anything else
 *
 * Only the strict form: a length that is a multiple of 4, every character in A-Z a-z 0-9 + /, and one or two
 * ``=`` at the very end only.  For such a text ``binascii.a2b_base64`` gives these bytes in strict mode and not
 * (the bits a last group leaves over are dropped, as it drops them); for anything else (blanks, line breaks,
 * other characters, padding elsewhere, a bad length) None, and the caller's ``base64.b64decode``, the reference,
 * decodes the text or names what is wrong.  Four table look-ups a group of four characters.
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
    Py_ssize_t sig = 0, digits = 0, frac = 0;  /* (a word may be longer than INT_MAX: counted past MAX_WORD) */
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
 * it is a plain integer of at most 9 digits; 0 for anything else (read_float decides).  The digits before and
 * after the point are read by two tight loops. */
static inline int quick_number(const unsigned char *s, Py_ssize_t *i, Py_ssize_t n, double *out, int *integer) {
    Py_ssize_t p = *i;
    int neg = 0;
    if (s[p] == '+' || s[p] == '-') neg = s[p++] == '-';
    uint64_t m = 0;
    Py_ssize_t first = p;
    unsigned d;
    while (p < n && (d = (unsigned)s[p] - '0') < 10) { m = m * 10 + d; p++; }
    Py_ssize_t digits = p - first, frac = -1;
    if (p < n && s[p] == '.') {
        Py_ssize_t point = ++p;
        while (p < n && (d = (unsigned)s[p] - '0') < 10) { m = m * 10 + d; p++; }
        frac = p - point;
        digits += frac;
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
    PyObject *arrays[4];  /* the bytearrays holding kinds, starts, ends, values (md5_tokens returns them: no copy) */
} TokenBuf;

static void token_buf_free(TokenBuf *b) {
    for (int k = 0; k < 4; k++) Py_CLEAR(b->arrays[k]);
}

static const Py_ssize_t TOKEN_BYTES[4] = {1, 8, 8, 8};

/* The four arrays resized to ``cap`` tokens (made the first time); -1 with an exception set, what was made
 * kept for token_buf_free. */
static int token_resize(TokenBuf *b, Py_ssize_t cap) {
    if ((size_t)cap > PY_SSIZE_T_MAX / 8) { PyErr_NoMemory(); return -1; }
    for (int k = 0; k < 4; k++) {
        if (!b->arrays[k]) {
            if (!(b->arrays[k] = PyByteArray_FromStringAndSize(NULL, cap * TOKEN_BYTES[k]))) return -1;
        } else if (PyByteArray_Resize(b->arrays[k], cap * TOKEN_BYTES[k]) < 0) {
            return -1;
        }
    }
    b->kinds = PyByteArray_AS_STRING(b->arrays[0]);
    b->starts = (int64_t *)PyByteArray_AS_STRING(b->arrays[1]);
    b->ends = (int64_t *)PyByteArray_AS_STRING(b->arrays[2]);
    b->values = (double *)PyByteArray_AS_STRING(b->arrays[3]);
    b->cap = cap;
    return 0;
}

/* Room for ``cap`` tokens: token_resize when more than the arrays hold. */
static int token_reserve(TokenBuf *b, Py_ssize_t cap) {
    return cap <= b->cap && b->arrays[0] ? 0 : token_resize(b, cap);
}

/* One token of md5_tokens' cut. */
typedef struct {
    int kind;
    Py_ssize_t start, end;
    double value;
} Md5Token;

enum { MD5_END = 0, MD5_TOKEN = 1, MD5_OTHER = -2 };

/* The next token of s[0..n) from *ip (blanks and comments skipped) into *t, *ip past it: MD5_TOKEN, MD5_END at the
 * end of the text, MD5_OTHER for a text md5_tokens leaves to the reference, -1 with an exception set. */
static inline int md5_next(const unsigned char *s, Py_ssize_t *ip, Py_ssize_t n, Md5Token *t) {
    Py_ssize_t i = *ip;
    for (;;) {
        while (i < n && (md5_class[s[i]] & C_SPACE)) i++;
        if (i >= n) { *ip = i; return MD5_END; }
        if (s[i] == '/' && i + 1 < n && s[i + 1] == '/') {  /* a comment, to the end of its line */
            while (i < n && s[i] != '\n') i++;
            continue;
        }
        break;
    }
    unsigned char c = s[i];
    t->start = i;
    t->value = Py_NAN;
    switch (c) {
    case '(': t->kind = T_LPAREN; t->end = *ip = i + 1; return MD5_TOKEN;
    case ')': t->kind = T_RPAREN; t->end = *ip = i + 1; return MD5_TOKEN;
    case '{': t->kind = T_LBRACE; t->end = *ip = i + 1; return MD5_TOKEN;
    case '}': t->kind = T_RBRACE; t->end = *ip = i + 1; return MD5_TOKEN;
    case '"': {
        Py_ssize_t close = i + 1;
        while (close < n && s[close] != '"' && s[close] != '\n') close++;
        if (close >= n || s[close] != '"') return MD5_OTHER;  /* not closed on its line */
        t->kind = T_STRING;
        t->end = *ip = close + 1;
        return MD5_TOKEN;
    }
    default:
        break;
    }
    if (c < 0x20 || c >= 0x7f) return MD5_OTHER;
    Py_ssize_t start = i, p = i;
    double v = Py_NAN;
    int quick_int = 0;
    if (quick_number(s, &p, n, &v, &quick_int)) {
        t->kind = quick_int ? T_INTEGER : T_NUMBER;
        t->value = v;
        t->end = *ip = p;
        return MD5_TOKEN;
    }
    int plain = read_float(s, &p, n, &v);  /* the usual word: a number, then a word stop */
    if (plain < 0) return -1;
    if (plain == 1 && (p == n || word_stop(s, p, n))) {
        if (!isfinite(v)) return MD5_OTHER;
        Py_ssize_t digits = start, stop = p;
        if (s[digits] == '+' || s[digits] == '-') digits++;
        while (digits < stop && is_digit(s[digits])) digits++;
        int integer = digits == stop && stop - start - (s[start] == '+' || s[start] == '-') <= 9;
        t->kind = integer ? T_INTEGER : T_NUMBER;
        t->value = v;
        t->end = *ip = p;
        return MD5_TOKEN;
    }
    while (i < n && !word_stop(s, i, n)) {
        if (s[i] < 0x20 || s[i] >= 0x7f) return MD5_OTHER;
        i++;
    }
    if (i - start <= 6) {  /* a short word's bytes, for the caller to compare with a literal */
        double code = 0;
        for (Py_ssize_t k = i; k-- > start;) code = code * 256 + s[k];
        t->value = code;
    }
    t->kind = T_WORD;
    t->end = *ip = i;
    return MD5_TOKEN;
}

/* A walk over a text's tokens (md5_scan, md5_mesh, md5_anim): the text and a read position, the token last read. */
typedef struct {
    const unsigned char *s;
    Py_ssize_t i, n;
    Md5Token t;
} Walk;

/* The next token into w->t (md5_next's, the usual number read by quick_number where it starts: md5_next would read
 * it so, as a number starts with none of the bytes it looks at first): MD5_TOKEN, MD5_END, MD5_OTHER, -1 with an
 * exception set. */
static inline int walk_next(Walk *w) {
    const unsigned char *s = w->s;
    Py_ssize_t i = w->i, end = w->n;
    while (i < end && (md5_class[s[i]] & C_SPACE)) i++;
    int integer;
    w->t.start = i;
    if (i < end && quick_number(s, &i, end, &w->t.value, &integer)) {
        w->t.kind = integer ? T_INTEGER : T_NUMBER;
        w->t.end = w->i = i;
        return MD5_TOKEN;
    }
    w->i = i;
    return md5_next(s, &w->i, end, &w->t);
}

/* The tokens of s[0..n) into ``b`` (walk_next's cut): 1 when read, 0 when the text is one md5_tokens leaves to
 * the reference, -1 with an exception set; the arrays are left for token_buf_free in every case.  The arrays and
 * the count are held in locals (a store through ``kinds`` may alias anything: kept in ``b`` they would be read
 * again after every store), put back in ``b`` to grow and at the end. */
static int md5_scan(const unsigned char *s, Py_ssize_t n, TokenBuf *bp) {
    TokenBuf b = *bp;
    int status = 1;
    Py_ssize_t count = b.count;
    /* a token every 5 bytes or so (Bob's files): one allocation, grown by doubling */
    if (n / 5 > 0 && token_reserve(&b, n / 5) < 0) { status = -1; goto done; }
    char *kinds = b.kinds;
    int64_t *starts = b.starts, *ends = b.ends;
    double *values = b.values;
    Py_ssize_t cap = b.cap;
    Walk w = {s, 0, n, {0}};
    int got;
    while ((got = walk_next(&w)) == MD5_TOKEN) {
        const Md5Token t = w.t;
        if (count == cap) {
            b.count = count;
            if (token_reserve(&b, cap ? 2 * cap : 1024) < 0) { status = -1; goto done; }
            kinds = b.kinds, starts = b.starts, ends = b.ends, values = b.values, cap = b.cap;
        }
        kinds[count] = (char)t.kind, starts[count] = t.start, ends[count] = t.end, values[count] = t.value;
        count++;
    }
    if (got != MD5_END) status = got == MD5_OTHER ? 0 : -1;
done:
    b.count = count;
    *bp = b;
    return status;
}

static PyObject *md5_tokens(PyObject *self, PyObject *text) {
    (void)self;
    const unsigned char *s;
    Py_ssize_t n;
    int got_text = text_bytes(text, "md5_tokens", 1, &s, &n);
    if (got_text < 0) return NULL;
    if (got_text == 0) Py_RETURN_NONE;
    TokenBuf b = {0};
    int scanned = md5_scan(s, n, &b);
    if (scanned < 0) { token_buf_free(&b); return NULL; }
    if (scanned == 0) { token_buf_free(&b); Py_RETURN_NONE; }
    /* the arrays cut to the tokens read and returned as they are */
    PyObject *out = token_resize(&b, b.count) < 0 ? NULL
                    : PyTuple_Pack(4, b.arrays[0], b.arrays[1], b.arrays[2], b.arrays[3]);
    token_buf_free(&b);
    return out;
}

static PyObject *dae_strip(PyObject *self, PyObject *args);  /* COLLADA: at the end of the file */
static PyObject *dae_numbers(PyObject *self, PyObject *args);
static PyObject *xml_counts(PyObject *self, PyObject *data);
static PyObject *dae_folded(PyObject *self, PyObject *args);  /* at the end of the file */
static PyObject *dae_fan(PyObject *self, PyObject *args);
static PyObject *md5_mesh(PyObject *self, PyObject *args);  /* MD5: at the end of the file */
static PyObject *md5_anim(PyObject *self, PyObject *text);
static PyObject *md5_tracks(PyObject *self, PyObject *args);
static PyObject *md5_skin(PyObject *self, PyObject *args);
static PyObject *md5_joints(PyObject *self, PyObject *args);

/* base64: four tables, each character's 6 bits already at their place in the group's 24; a character outside
 * the alphabet has bit 24 set in all four, so one OR of a group's look-ups tells a bad group. */
static uint32_t B64[4][256];
static int b64_ready = 0;

static void b64_tables(void) {
    static const char ALPHABET[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int k = 0; k < 4; k++)
        for (int c = 0; c < 256; c++) B64[k][c] = 1u << 24;
    for (uint32_t v = 0; v < 64; v++) {
        unsigned char c = (unsigned char)ALPHABET[v];
        B64[0][c] = v << 18;
        B64[1][c] = v << 12;
        B64[2][c] = v << 6;
        B64[3][c] = v;
    }
    b64_ready = 1;
}

static PyObject *base64_decode(PyObject *self, PyObject *text) {
    const unsigned char *s;
    Py_ssize_t n;
    Py_buffer view = {0};
    int viewed = 0;
    if (PyUnicode_Check(text)) {  /* an ASCII str's own bytes (no copy); any other str (a lone surrogate too): None */
        if (!PyUnicode_IS_ASCII(text)) Py_RETURN_NONE;
        s = (const unsigned char *)PyUnicode_DATA(text);
        n = PyUnicode_GET_LENGTH(text);
    } else {
        if (PyObject_GetBuffer(text, &view, PyBUF_SIMPLE) < 0) {  /* no bytes in one piece: b64decode decides */
            if (!PyErr_ExceptionMatches(PyExc_TypeError) && !PyErr_ExceptionMatches(PyExc_BufferError)) return NULL;
            PyErr_Clear();
            Py_RETURN_NONE;
        }
        viewed = 1;
        s = (const unsigned char *)view.buf;
        n = view.len;
    }
    PyObject *out = NULL;
    if (n % 4) goto none;
    Py_ssize_t pad = 0;
    if (n && s[n - 1] == '=') pad = s[n - 2] == '=' ? 2 : 1;
    Py_ssize_t groups = n / 4, full = pad ? groups - 1 : groups;
    out = PyBytes_FromStringAndSize(NULL, groups * 3 - pad);
    if (out == NULL) goto done;
    unsigned char *o = (unsigned char *)PyBytes_AS_STRING(out);
    if (!b64_ready) b64_tables();
    uint32_t bad = 0;
    for (Py_ssize_t g = 0; g < full; g++, s += 4, o += 3) {
        uint32_t v = B64[0][s[0]] | B64[1][s[1]] | B64[2][s[2]] | B64[3][s[3]];
        bad |= v;
        o[0] = (unsigned char)(v >> 16);
        o[1] = (unsigned char)(v >> 8);
        o[2] = (unsigned char)v;
    }
    if (pad) {  /* "xy==" or "xyz=": the padding's own places read as zero bits */
        uint32_t v = B64[0][s[0]] | B64[1][s[1]] | (pad == 1 ? B64[2][s[2]] : 0);
        bad |= v;
        o[0] = (unsigned char)(v >> 16);
        if (pad == 1) o[1] = (unsigned char)(v >> 8);
    }
    if (bad >> 24) {
        Py_CLEAR(out);
        goto none;
    }
    goto done;
none:
    out = Py_NewRef(Py_None);
done:
    if (viewed) PyBuffer_Release(&view);
    return out;
}

static PyMethodDef methods[] = {
    {"decimals", decimals, METH_VARARGS, "Plain decimal numbers of a text as float64 / int64 bytes, or None."},
    {"md5_tokens", md5_tokens, METH_O, "Tokens of an MD5 text as (kinds, starts, ends, values) bytes, or None."},
    {"dae_strip", dae_strip, METH_VARARGS, "A COLLADA document with its long number runs cut out, and where they were."},
    {"dae_numbers", dae_numbers, METH_VARARGS, "decimals(data[start:end], False, integer), read in place."},
    {"xml_counts", xml_counts, METH_O, "(data.count(b'<'), b'</', b'=\"', b\"='\"): the counts of an XML tree's size."},
    {"dae_folded", dae_folded, METH_VARARGS, "The polygons whose fan folds over itself (collada.geometry.fix_concave)."},
    {"dae_fan", dae_fan, METH_VARARGS, "The fan triangles of polygons packed back to back (collada.geometry._fan), or None."},
    {"md5_mesh", md5_mesh, METH_VARARGS, "A whole .md5mesh's joints and meshes as bytearrays, or None."},
    {"md5_anim", md5_anim, METH_O, "A whole .md5anim's hierarchy, bounds, base frame and frames as bytearrays, or None."},
    {"md5_tracks", md5_tracks, METH_VARARGS, "An md5anim clip's translation and rotation key blocks, or None."},
    {"md5_skin", md5_skin, METH_VARARGS, "The bind-pose positions, normals and skin weights of md5 mesh records, or None."},
    {"md5_joints", md5_joints, METH_VARARGS, "An md5mesh's completed, parent-relative and bind joints, or None."},
    {"base64", base64_decode, METH_O, "Strict standard base64 text decoded, or None for anything else."},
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
 *   dae_strip(data, marker, min_run) -> (stripped, runs, breaks)  or  None
 *
 * ``data``: the bytes of an XML document in an ASCII-compatible encoding with no DOCTYPE (the caller checks both).
 * A light lexer walks its markup (comments, CDATA sections, processing instructions, end tags, start tags with
 * their quoted attribute values) and, in the content of a start tag named float_array, int_array, p, v or vcount
 * (no prefix, not empty-element), finds a run of number bytes ``[0-9+-.eE]`` and XML blanks that reaches that
 * element's end tag (``</name>``, blanks allowed before ``>``) and is at least ``min_run`` bytes long.  In
 * ``stripped`` each such run is replaced by ``marker`` followed by the run's number (0, 1, ...) in decimal, every
 * default namespace declaration (an attribute ``xmlns``) is left out, and so is every tail of blanks only: the blanks
 * after an end tag or an empty-element tag up to the next start or end tag (not a comment, CDATA section or processing
 * instruction: the whole tail, which the loader never reads; the element's tail is then None); ``runs``: native int64
 * (start, end) offsets of the runs in ``data``, two a run; ``breaks``: native int64 (at, count) pairs, one for each
 * cut-out piece (a run, a tail, or a namespace declaration with the blanks before it) that holds line ends: ``at`` its
 * offset in ``stripped``,
 * ``count`` its line ends as expat counts them (CR LF, CR and LF one each), so that a line of ``stripped`` is found
 * again in ``data`` without it (``reader.element_line``).  Expat then reads ``stripped`` into the same tree as ``data`` less the runs'
 * text (a run holds no markup and no reference: its text is its bytes, line ends normalized) and the blank tails,
 * and with no namespace on any tag (no tag has a prefix, and no default namespace is declared any more).
 *
 * None (the caller reads ``data`` as it is) where the lexer would have to guess: a tag name with a prefix (``:``),
 * markup not closed, ``<!`` other than a comment or CDATA section, an attribute without ``=`` and a quoted value,
 * a default namespace declared twice in a tag or to a value other than printable ASCII without ``<``, ``&`` or ``}``
 * (or to the xml / xmlns namespaces: expat's errors), ``marker`` shorter than 1 byte or ``min_run`` too short for the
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
 * ASCII, no markup or reference, no '}': ElementTree's namespace separator, refused in a namespace by expat 2.4.5 and
 * later; not the xml / xmlns namespaces), so that leaving it out hides no error of it. */
static int dae_plain_uri(const unsigned char *v, Py_ssize_t len) {
    for (Py_ssize_t k = 0; k < len; k++)
        if (v[k] < 0x20 || v[k] > 0x7e || v[k] == '<' || v[k] == '&' || v[k] == '}') return 0;
    static const char *reserved[] = {"http://www.w3.org/XML/1998/namespace", "http://www.w3.org/2000/xmlns/"};
    for (size_t k = 0; k < 2; k++)
        if ((size_t)len == strlen(reserved[k]) && memcmp(v, reserved[k], (size_t)len) == 0) return 0;
    return 1;
}

/* The line ends of s[a..b) as expat counts them: LF, CR LF and a lone CR one each (memchr from one to the next). */
static Py_ssize_t dae_line_ends(const unsigned char *s, Py_ssize_t a, Py_ssize_t b) {
    Py_ssize_t count = 0;
    const unsigned char *p, *end = s + b;
    for (p = s + a; p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL; p++) count++;
    for (p = s + a; p < end && (p = memchr(p, '\r', (size_t)(end - p))) != NULL; p++) count += p + 1 == end || p[1] != '\n';
    return count;
}

/* A pair (a, b) onto one of dae_strip's int64 pair arrays (its runs, its breaks), grown by doubling: 0, or -1 with
 * MemoryError set. */
static int dae_pair(int64_t **pairs, Py_ssize_t *count, Py_ssize_t *cap, Py_ssize_t a, Py_ssize_t b) {
    if (*count == *cap) {
        Py_ssize_t grown = *cap ? 2 * *cap : 64;
        int64_t *more = PyMem_Realloc(*pairs, (size_t)grown * 2 * sizeof(int64_t));
        if (!more) { PyErr_NoMemory(); return -1; }
        *pairs = more;
        *cap = grown;
    }
    (*pairs)[2 * *count] = a;
    (*pairs)[2 * *count + 1] = b;
    (*count)++;
    return 0;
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

/* The end of a tail of blanks at i (just past an end tag or an empty-element tag) that reaches a start or end tag,
 * which dae_strip cuts out, with its line ends as dae_line_ends counts them in *ends; i where there is none. */
static Py_ssize_t dae_tail(const unsigned char *s, Py_ssize_t i, Py_ssize_t n, Py_ssize_t *ends) {
    Py_ssize_t j = i, count = 0;
    for (; j < n && dae_blank(s[j]); j++) count += s[j] == '\n' || (s[j] == '\r' && (j + 1 == n || s[j + 1] != '\n'));
    if (j == i || j + 1 >= n || s[j] != '<' || s[j + 1] == '!' || s[j + 1] == '?') return i;
    *ends = count;
    return j;
}

static PyObject *dae_strip(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer data, marker;
    Py_ssize_t min_run;
    if (!PyArg_ParseTuple(args, "y*y*n", &data, &marker, &min_run)) return NULL;
    const unsigned char *s = data.buf, *mk = marker.buf;
    Py_ssize_t n = data.len, mlen = marker.len;
    PyObject *result = NULL, *out = NULL;
    int64_t *runs = NULL, *breaks = NULL;
    Py_ssize_t nruns = 0, cap = 0, w = 0, copied = 0;  /* w: bytes written; copied: data consumed */
    Py_ssize_t nbreaks = 0, breaks_cap = 0, ends;
    if (mlen < 1 || min_run < mlen + 20) goto other;
    dae_tables();
    out = PyBytes_FromStringAndSize(NULL, n);
    if (!out) goto done;
    unsigned char *o = (unsigned char *)PyBytes_AS_STRING(out);
#define DAE_COPY(upto) do { memcpy(o + w, s + copied, (size_t)((upto) - copied)); w += (upto) - copied; copied = (upto); } while (0)
/* an element has just ended at i: its tail of blanks, if it has one that dae_tail cuts, left out */
#define DAE_TAIL() do { \
        Py_ssize_t tail = dae_tail(s, i, n, &ends); \
        if (tail > i) { \
            DAE_COPY(i); \
            if (ends && dae_pair(&breaks, &nbreaks, &breaks_cap, w, ends) < 0) goto done; \
            copied = i = tail; \
        } \
    } while (0)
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
            DAE_TAIL();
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
                if ((ends = dae_line_ends(s, before, p)) && dae_pair(&breaks, &nbreaks, &breaks_cap, w, ends) < 0)
                    goto done;
            }
        }
        if (s[p] == '/') {  /* an empty element */
            if (p + 1 >= n || s[p + 1] != '>') goto other;
            i = p + 2;
            DAE_TAIL();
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
        if (dae_pair(&runs, &nruns, &cap, i, end) < 0) goto done;
        DAE_COPY(i);
        if ((ends = dae_line_ends(s, i, end)) && dae_pair(&breaks, &nbreaks, &breaks_cap, w, ends) < 0) goto done;
        memcpy(o + w, mk, (size_t)mlen);  /* the marker and the number fit in the run (min_run) */
        w += mlen;
        w += sprintf((char *)o + w, "%zd", nruns - 1);  /* (the run's number: dae_pair has counted it) */
        copied = end;
        i = gt + 1;
        DAE_TAIL();
    }
    DAE_COPY(n);
#undef DAE_TAIL
#undef DAE_COPY
    if (_PyBytes_Resize(&out, w) < 0) goto done;  /* (frees out on failure) */
    static const char none[1] = "";
    result = Py_BuildValue("(Oy#y#)", out, nruns ? (const char *)runs : none, nruns * 2 * (Py_ssize_t)sizeof(int64_t),
                           nbreaks ? (const char *)breaks : none, nbreaks * 2 * (Py_ssize_t)sizeof(int64_t));
    goto done;
other:
    result = Py_None;
    Py_INCREF(result);
done:
    Py_XDECREF(out);
    PyMem_Free(runs);
    PyMem_Free(breaks);
    PyBuffer_Release(&data);
    PyBuffer_Release(&marker);
    return result;
}


/*   dae_numbers(data, start, end, integer[, hint]) -> bytearray or None: exactly
 * ``decimals(data[start:end], False, integer)``; ``hint`` (the file's count of the numbers, not trusted) sizes the
 * result where it is at least 1 and below the most the run can hold (else the room for that most, shrunk after;
 * a run of more numbers than the hint grows to it).  The text (a number run ``dae_strip`` found) is read in place
 * and faster: a float of at most 19 digits whose digits make an
 * integer m <= 2**53 and whose decimal exponent (less its fraction digits) is within +-22 is read in one loop as
 * m times or over that power of ten (both exact doubles: one correctly rounded operation, so the value read_float
 * gives, by the same operation or PyOS_string_to_double, correctly rounded too), another float of at most 19 digits
 * by Eisel-Lemire (correctly rounded as well), any other word by ``read_float`` / ``read_int`` themselves. */

static unsigned char dae_space[256];

#ifdef __SIZEOF_INT128__
/* Eisel-Lemire (Lemire, "Number parsing at a gigabyte per second", 2021, as fast_float does it): the correctly
 * rounded double of w * 10**q (w < 2**64 nonzero, -342 <= q <= 308) from a 128-bit truncation of 5**q, or 0 where it
 * cannot tell (a subnormal or infinite result; the caller then asks read_float).  DAE_POW5: for q = -342 ... 308 the
 * 128 leading bits of 5**q (q >= 0: 5**q shifted to 128 bits, truncated; q < 0: with z the bit length of 5**-q,
 * 2**(z + 127) // 5**-q + 1 for q >= -27, else 2**(2z + 128) // 5**-q + 1 truncated to 128 bits), high word first:
 * fast_float's power_of_five_128 table. */
static const uint64_t DAE_POW5[1302] = {
    0xeef453d6923bd65a, 0x113faa2906a13b3f, 0x9558b4661b6565f8, 0x4ac7ca59a424c507,
    0xbaaee17fa23ebf76, 0x5d79bcf00d2df649, 0xe95a99df8ace6f53, 0xf4d82c2c107973dc,
    0x91d8a02bb6c10594, 0x79071b9b8a4be869, 0xb64ec836a47146f9, 0x9748e2826cdee284,
    0xe3e27a444d8d98b7, 0xfd1b1b2308169b25, 0x8e6d8c6ab0787f72, 0xfe30f0f5e50e20f7,
    0xb208ef855c969f4f, 0xbdbd2d335e51a935, 0xde8b2b66b3bc4723, 0xad2c788035e61382,
    0x8b16fb203055ac76, 0x4c3bcb5021afcc31, 0xaddcb9e83c6b1793, 0xdf4abe242a1bbf3d,
    0xd953e8624b85dd78, 0xd71d6dad34a2af0d, 0x87d4713d6f33aa6b, 0x8672648c40e5ad68,
    0xa9c98d8ccb009506, 0x680efdaf511f18c2, 0xd43bf0effdc0ba48, 0x0212bd1b2566def2,
    0x84a57695fe98746d, 0x014bb630f7604b57, 0xa5ced43b7e3e9188, 0x419ea3bd35385e2d,
    0xcf42894a5dce35ea, 0x52064cac828675b9, 0x818995ce7aa0e1b2, 0x7343efebd1940993,
    0xa1ebfb4219491a1f, 0x1014ebe6c5f90bf8, 0xca66fa129f9b60a6, 0xd41a26e077774ef6,
    0xfd00b897478238d0, 0x8920b098955522b4, 0x9e20735e8cb16382, 0x55b46e5f5d5535b0,
    0xc5a890362fddbc62, 0xeb2189f734aa831d, 0xf712b443bbd52b7b, 0xa5e9ec7501d523e4,
    0x9a6bb0aa55653b2d, 0x47b233c92125366e, 0xc1069cd4eabe89f8, 0x999ec0bb696e840a,
    0xf148440a256e2c76, 0xc00670ea43ca250d, 0x96cd2a865764dbca, 0x380406926a5e5728,
    0xbc807527ed3e12bc, 0xc605083704f5ecf2, 0xeba09271e88d976b, 0xf7864a44c633682e,
    0x93445b8731587ea3, 0x7ab3ee6afbe0211d, 0xb8157268fdae9e4c, 0x5960ea05bad82964,
    0xe61acf033d1a45df, 0x6fb92487298e33bd, 0x8fd0c16206306bab, 0xa5d3b6d479f8e056,
    0xb3c4f1ba87bc8696, 0x8f48a4899877186c, 0xe0b62e2929aba83c, 0x331acdabfe94de87,
    0x8c71dcd9ba0b4925, 0x9ff0c08b7f1d0b14, 0xaf8e5410288e1b6f, 0x07ecf0ae5ee44dd9,
    0xdb71e91432b1a24a, 0xc9e82cd9f69d6150, 0x892731ac9faf056e, 0xbe311c083a225cd2,
    0xab70fe17c79ac6ca, 0x6dbd630a48aaf406, 0xd64d3d9db981787d, 0x092cbbccdad5b108,
    0x85f0468293f0eb4e, 0x25bbf56008c58ea5, 0xa76c582338ed2621, 0xaf2af2b80af6f24e,
    0xd1476e2c07286faa, 0x1af5af660db4aee1, 0x82cca4db847945ca, 0x50d98d9fc890ed4d,
    0xa37fce126597973c, 0xe50ff107bab528a0, 0xcc5fc196fefd7d0c, 0x1e53ed49a96272c8,
    0xff77b1fcbebcdc4f, 0x25e8e89c13bb0f7a, 0x9faacf3df73609b1, 0x77b191618c54e9ac,
    0xc795830d75038c1d, 0xd59df5b9ef6a2417, 0xf97ae3d0d2446f25, 0x4b0573286b44ad1d,
    0x9becce62836ac577, 0x4ee367f9430aec32, 0xc2e801fb244576d5, 0x229c41f793cda73f,
    0xf3a20279ed56d48a, 0x6b43527578c1110f, 0x9845418c345644d6, 0x830a13896b78aaa9,
    0xbe5691ef416bd60c, 0x23cc986bc656d553, 0xedec366b11c6cb8f, 0x2cbfbe86b7ec8aa8,
    0x94b3a202eb1c3f39, 0x7bf7d71432f3d6a9, 0xb9e08a83a5e34f07, 0xdaf5ccd93fb0cc53,
    0xe858ad248f5c22c9, 0xd1b3400f8f9cff68, 0x91376c36d99995be, 0x23100809b9c21fa1,
    0xb58547448ffffb2d, 0xabd40a0c2832a78a, 0xe2e69915b3fff9f9, 0x16c90c8f323f516c,
    0x8dd01fad907ffc3b, 0xae3da7d97f6792e3, 0xb1442798f49ffb4a, 0x99cd11cfdf41779c,
    0xdd95317f31c7fa1d, 0x40405643d711d583, 0x8a7d3eef7f1cfc52, 0x482835ea666b2572,
    0xad1c8eab5ee43b66, 0xda3243650005eecf, 0xd863b256369d4a40, 0x90bed43e40076a82,
    0x873e4f75e2224e68, 0x5a7744a6e804a291, 0xa90de3535aaae202, 0x711515d0a205cb36,
    0xd3515c2831559a83, 0x0d5a5b44ca873e03, 0x8412d9991ed58091, 0xe858790afe9486c2,
    0xa5178fff668ae0b6, 0x626e974dbe39a872, 0xce5d73ff402d98e3, 0xfb0a3d212dc8128f,
    0x80fa687f881c7f8e, 0x7ce66634bc9d0b99, 0xa139029f6a239f72, 0x1c1fffc1ebc44e80,
    0xc987434744ac874e, 0xa327ffb266b56220, 0xfbe9141915d7a922, 0x4bf1ff9f0062baa8,
    0x9d71ac8fada6c9b5, 0x6f773fc3603db4a9, 0xc4ce17b399107c22, 0xcb550fb4384d21d3,
    0xf6019da07f549b2b, 0x7e2a53a146606a48, 0x99c102844f94e0fb, 0x2eda7444cbfc426d,
    0xc0314325637a1939, 0xfa911155fefb5308, 0xf03d93eebc589f88, 0x793555ab7eba27ca,
    0x96267c7535b763b5, 0x4bc1558b2f3458de, 0xbbb01b9283253ca2, 0x9eb1aaedfb016f16,
    0xea9c227723ee8bcb, 0x465e15a979c1cadc, 0x92a1958a7675175f, 0x0bfacd89ec191ec9,
    0xb749faed14125d36, 0xcef980ec671f667b, 0xe51c79a85916f484, 0x82b7e12780e7401a,
    0x8f31cc0937ae58d2, 0xd1b2ecb8b0908810, 0xb2fe3f0b8599ef07, 0x861fa7e6dcb4aa15,
    0xdfbdcece67006ac9, 0x67a791e093e1d49a, 0x8bd6a141006042bd, 0xe0c8bb2c5c6d24e0,
    0xaecc49914078536d, 0x58fae9f773886e18, 0xda7f5bf590966848, 0xaf39a475506a899e,
    0x888f99797a5e012d, 0x6d8406c952429603, 0xaab37fd7d8f58178, 0xc8e5087ba6d33b83,
    0xd5605fcdcf32e1d6, 0xfb1e4a9a90880a64, 0x855c3be0a17fcd26, 0x5cf2eea09a55067f,
    0xa6b34ad8c9dfc06f, 0xf42faa48c0ea481e, 0xd0601d8efc57b08b, 0xf13b94daf124da26,
    0x823c12795db6ce57, 0x76c53d08d6b70858, 0xa2cb1717b52481ed, 0x54768c4b0c64ca6e,
    0xcb7ddcdda26da268, 0xa9942f5dcf7dfd09, 0xfe5d54150b090b02, 0xd3f93b35435d7c4c,
    0x9efa548d26e5a6e1, 0xc47bc5014a1a6daf, 0xc6b8e9b0709f109a, 0x359ab6419ca1091b,
    0xf867241c8cc6d4c0, 0xc30163d203c94b62, 0x9b407691d7fc44f8, 0x79e0de63425dcf1d,
    0xc21094364dfb5636, 0x985915fc12f542e4, 0xf294b943e17a2bc4, 0x3e6f5b7b17b2939d,
    0x979cf3ca6cec5b5a, 0xa705992ceecf9c42, 0xbd8430bd08277231, 0x50c6ff782a838353,
    0xece53cec4a314ebd, 0xa4f8bf5635246428, 0x940f4613ae5ed136, 0x871b7795e136be99,
    0xb913179899f68584, 0x28e2557b59846e3f, 0xe757dd7ec07426e5, 0x331aeada2fe589cf,
    0x9096ea6f3848984f, 0x3ff0d2c85def7621, 0xb4bca50b065abe63, 0x0fed077a756b53a9,
    0xe1ebce4dc7f16dfb, 0xd3e8495912c62894, 0x8d3360f09cf6e4bd, 0x64712dd7abbbd95c,
    0xb080392cc4349dec, 0xbd8d794d96aacfb3, 0xdca04777f541c567, 0xecf0d7a0fc5583a0,
    0x89e42caaf9491b60, 0xf41686c49db57244, 0xac5d37d5b79b6239, 0x311c2875c522ced5,
    0xd77485cb25823ac7, 0x7d633293366b828b, 0x86a8d39ef77164bc, 0xae5dff9c02033197,
    0xa8530886b54dbdeb, 0xd9f57f830283fdfc, 0xd267caa862a12d66, 0xd072df63c324fd7b,
    0x8380dea93da4bc60, 0x4247cb9e59f71e6d, 0xa46116538d0deb78, 0x52d9be85f074e608,
    0xcd795be870516656, 0x67902e276c921f8b, 0x806bd9714632dff6, 0x00ba1cd8a3db53b6,
    0xa086cfcd97bf97f3, 0x80e8a40eccd228a4, 0xc8a883c0fdaf7df0, 0x6122cd128006b2cd,
    0xfad2a4b13d1b5d6c, 0x796b805720085f81, 0x9cc3a6eec6311a63, 0xcbe3303674053bb0,
    0xc3f490aa77bd60fc, 0xbedbfc4411068a9c, 0xf4f1b4d515acb93b, 0xee92fb5515482d44,
    0x991711052d8bf3c5, 0x751bdd152d4d1c4a, 0xbf5cd54678eef0b6, 0xd262d45a78a0635d,
    0xef340a98172aace4, 0x86fb897116c87c34, 0x9580869f0e7aac0e, 0xd45d35e6ae3d4da0,
    0xbae0a846d2195712, 0x8974836059cca109, 0xe998d258869facd7, 0x2bd1a438703fc94b,
    0x91ff83775423cc06, 0x7b6306a34627ddcf, 0xb67f6455292cbf08, 0x1a3bc84c17b1d542,
    0xe41f3d6a7377eeca, 0x20caba5f1d9e4a93, 0x8e938662882af53e, 0x547eb47b7282ee9c,
    0xb23867fb2a35b28d, 0xe99e619a4f23aa43, 0xdec681f9f4c31f31, 0x6405fa00e2ec94d4,
    0x8b3c113c38f9f37e, 0xde83bc408dd3dd04, 0xae0b158b4738705e, 0x9624ab50b148d445,
    0xd98ddaee19068c76, 0x3badd624dd9b0957, 0x87f8a8d4cfa417c9, 0xe54ca5d70a80e5d6,
    0xa9f6d30a038d1dbc, 0x5e9fcf4ccd211f4c, 0xd47487cc8470652b, 0x7647c3200069671f,
    0x84c8d4dfd2c63f3b, 0x29ecd9f40041e073, 0xa5fb0a17c777cf09, 0xf468107100525890,
    0xcf79cc9db955c2cc, 0x7182148d4066eeb4, 0x81ac1fe293d599bf, 0xc6f14cd848405530,
    0xa21727db38cb002f, 0xb8ada00e5a506a7c, 0xca9cf1d206fdc03b, 0xa6d90811f0e4851c,
    0xfd442e4688bd304a, 0x908f4a166d1da663, 0x9e4a9cec15763e2e, 0x9a598e4e043287fe,
    0xc5dd44271ad3cdba, 0x40eff1e1853f29fd, 0xf7549530e188c128, 0xd12bee59e68ef47c,
    0x9a94dd3e8cf578b9, 0x82bb74f8301958ce, 0xc13a148e3032d6e7, 0xe36a52363c1faf01,
    0xf18899b1bc3f8ca1, 0xdc44e6c3cb279ac1, 0x96f5600f15a7b7e5, 0x29ab103a5ef8c0b9,
    0xbcb2b812db11a5de, 0x7415d448f6b6f0e7, 0xebdf661791d60f56, 0x111b495b3464ad21,
    0x936b9fcebb25c995, 0xcab10dd900beec34, 0xb84687c269ef3bfb, 0x3d5d514f40eea742,
    0xe65829b3046b0afa, 0x0cb4a5a3112a5112, 0x8ff71a0fe2c2e6dc, 0x47f0e785eaba72ab,
    0xb3f4e093db73a093, 0x59ed216765690f56, 0xe0f218b8d25088b8, 0x306869c13ec3532c,
    0x8c974f7383725573, 0x1e414218c73a13fb, 0xafbd2350644eeacf, 0xe5d1929ef90898fa,
    0xdbac6c247d62a583, 0xdf45f746b74abf39, 0x894bc396ce5da772, 0x6b8bba8c328eb783,
    0xab9eb47c81f5114f, 0x066ea92f3f326564, 0xd686619ba27255a2, 0xc80a537b0efefebd,
    0x8613fd0145877585, 0xbd06742ce95f5f36, 0xa798fc4196e952e7, 0x2c48113823b73704,
    0xd17f3b51fca3a7a0, 0xf75a15862ca504c5, 0x82ef85133de648c4, 0x9a984d73dbe722fb,
    0xa3ab66580d5fdaf5, 0xc13e60d0d2e0ebba, 0xcc963fee10b7d1b3, 0x318df905079926a8,
    0xffbbcfe994e5c61f, 0xfdf17746497f7052, 0x9fd561f1fd0f9bd3, 0xfeb6ea8bedefa633,
    0xc7caba6e7c5382c8, 0xfe64a52ee96b8fc0, 0xf9bd690a1b68637b, 0x3dfdce7aa3c673b0,
    0x9c1661a651213e2d, 0x06bea10ca65c084e, 0xc31bfa0fe5698db8, 0x486e494fcff30a62,
    0xf3e2f893dec3f126, 0x5a89dba3c3efccfa, 0x986ddb5c6b3a76b7, 0xf89629465a75e01c,
    0xbe89523386091465, 0xf6bbb397f1135823, 0xee2ba6c0678b597f, 0x746aa07ded582e2c,
    0x94db483840b717ef, 0xa8c2a44eb4571cdc, 0xba121a4650e4ddeb, 0x92f34d62616ce413,
    0xe896a0d7e51e1566, 0x77b020baf9c81d17, 0x915e2486ef32cd60, 0x0ace1474dc1d122e,
    0xb5b5ada8aaff80b8, 0x0d819992132456ba, 0xe3231912d5bf60e6, 0x10e1fff697ed6c69,
    0x8df5efabc5979c8f, 0xca8d3ffa1ef463c1, 0xb1736b96b6fd83b3, 0xbd308ff8a6b17cb2,
    0xddd0467c64bce4a0, 0xac7cb3f6d05ddbde, 0x8aa22c0dbef60ee4, 0x6bcdf07a423aa96b,
    0xad4ab7112eb3929d, 0x86c16c98d2c953c6, 0xd89d64d57a607744, 0xe871c7bf077ba8b7,
    0x87625f056c7c4a8b, 0x11471cd764ad4972, 0xa93af6c6c79b5d2d, 0xd598e40d3dd89bcf,
    0xd389b47879823479, 0x4aff1d108d4ec2c3, 0x843610cb4bf160cb, 0xcedf722a585139ba,
    0xa54394fe1eedb8fe, 0xc2974eb4ee658828, 0xce947a3da6a9273e, 0x733d226229feea32,
    0x811ccc668829b887, 0x0806357d5a3f525f, 0xa163ff802a3426a8, 0xca07c2dcb0cf26f7,
    0xc9bcff6034c13052, 0xfc89b393dd02f0b5, 0xfc2c3f3841f17c67, 0xbbac2078d443ace2,
    0x9d9ba7832936edc0, 0xd54b944b84aa4c0d, 0xc5029163f384a931, 0x0a9e795e65d4df11,
    0xf64335bcf065d37d, 0x4d4617b5ff4a16d5, 0x99ea0196163fa42e, 0x504bced1bf8e4e45,
    0xc06481fb9bcf8d39, 0xe45ec2862f71e1d6, 0xf07da27a82c37088, 0x5d767327bb4e5a4c,
    0x964e858c91ba2655, 0x3a6a07f8d510f86f, 0xbbe226efb628afea, 0x890489f70a55368b,
    0xeadab0aba3b2dbe5, 0x2b45ac74ccea842e, 0x92c8ae6b464fc96f, 0x3b0b8bc90012929d,
    0xb77ada0617e3bbcb, 0x09ce6ebb40173744, 0xe55990879ddcaabd, 0xcc420a6a101d0515,
    0x8f57fa54c2a9eab6, 0x9fa946824a12232d, 0xb32df8e9f3546564, 0x47939822dc96abf9,
    0xdff9772470297ebd, 0x59787e2b93bc56f7, 0x8bfbea76c619ef36, 0x57eb4edb3c55b65a,
    0xaefae51477a06b03, 0xede622920b6b23f1, 0xdab99e59958885c4, 0xe95fab368e45eced,
    0x88b402f7fd75539b, 0x11dbcb0218ebb414, 0xaae103b5fcd2a881, 0xd652bdc29f26a119,
    0xd59944a37c0752a2, 0x4be76d3346f0495f, 0x857fcae62d8493a5, 0x6f70a4400c562ddb,
    0xa6dfbd9fb8e5b88e, 0xcb4ccd500f6bb952, 0xd097ad07a71f26b2, 0x7e2000a41346a7a7,
    0x825ecc24c873782f, 0x8ed400668c0c28c8, 0xa2f67f2dfa90563b, 0x728900802f0f32fa,
    0xcbb41ef979346bca, 0x4f2b40a03ad2ffb9, 0xfea126b7d78186bc, 0xe2f610c84987bfa8,
    0x9f24b832e6b0f436, 0x0dd9ca7d2df4d7c9, 0xc6ede63fa05d3143, 0x91503d1c79720dbb,
    0xf8a95fcf88747d94, 0x75a44c6397ce912a, 0x9b69dbe1b548ce7c, 0xc986afbe3ee11aba,
    0xc24452da229b021b, 0xfbe85badce996168, 0xf2d56790ab41c2a2, 0xfae27299423fb9c3,
    0x97c560ba6b0919a5, 0xdccd879fc967d41a, 0xbdb6b8e905cb600f, 0x5400e987bbc1c920,
    0xed246723473e3813, 0x290123e9aab23b68, 0x9436c0760c86e30b, 0xf9a0b6720aaf6521,
    0xb94470938fa89bce, 0xf808e40e8d5b3e69, 0xe7958cb87392c2c2, 0xb60b1d1230b20e04,
    0x90bd77f3483bb9b9, 0xb1c6f22b5e6f48c2, 0xb4ecd5f01a4aa828, 0x1e38aeb6360b1af3,
    0xe2280b6c20dd5232, 0x25c6da63c38de1b0, 0x8d590723948a535f, 0x579c487e5a38ad0e,
    0xb0af48ec79ace837, 0x2d835a9df0c6d851, 0xdcdb1b2798182244, 0xf8e431456cf88e65,
    0x8a08f0f8bf0f156b, 0x1b8e9ecb641b58ff, 0xac8b2d36eed2dac5, 0xe272467e3d222f3f,
    0xd7adf884aa879177, 0x5b0ed81dcc6abb0f, 0x86ccbb52ea94baea, 0x98e947129fc2b4e9,
    0xa87fea27a539e9a5, 0x3f2398d747b36224, 0xd29fe4b18e88640e, 0x8eec7f0d19a03aad,
    0x83a3eeeef9153e89, 0x1953cf68300424ac, 0xa48ceaaab75a8e2b, 0x5fa8c3423c052dd7,
    0xcdb02555653131b6, 0x3792f412cb06794d, 0x808e17555f3ebf11, 0xe2bbd88bbee40bd0,
    0xa0b19d2ab70e6ed6, 0x5b6aceaeae9d0ec4, 0xc8de047564d20a8b, 0xf245825a5a445275,
    0xfb158592be068d2e, 0xeed6e2f0f0d56712, 0x9ced737bb6c4183d, 0x55464dd69685606b,
    0xc428d05aa4751e4c, 0xaa97e14c3c26b886, 0xf53304714d9265df, 0xd53dd99f4b3066a8,
    0x993fe2c6d07b7fab, 0xe546a8038efe4029, 0xbf8fdb78849a5f96, 0xde98520472bdd033,
    0xef73d256a5c0f77c, 0x963e66858f6d4440, 0x95a8637627989aad, 0xdde7001379a44aa8,
    0xbb127c53b17ec159, 0x5560c018580d5d52, 0xe9d71b689dde71af, 0xaab8f01e6e10b4a6,
    0x9226712162ab070d, 0xcab3961304ca70e8, 0xb6b00d69bb55c8d1, 0x3d607b97c5fd0d22,
    0xe45c10c42a2b3b05, 0x8cb89a7db77c506a, 0x8eb98a7a9a5b04e3, 0x77f3608e92adb242,
    0xb267ed1940f1c61c, 0x55f038b237591ed3, 0xdf01e85f912e37a3, 0x6b6c46dec52f6688,
    0x8b61313bbabce2c6, 0x2323ac4b3b3da015, 0xae397d8aa96c1b77, 0xabec975e0a0d081a,
    0xd9c7dced53c72255, 0x96e7bd358c904a21, 0x881cea14545c7575, 0x7e50d64177da2e54,
    0xaa242499697392d2, 0xdde50bd1d5d0b9e9, 0xd4ad2dbfc3d07787, 0x955e4ec64b44e864,
    0x84ec3c97da624ab4, 0xbd5af13bef0b113e, 0xa6274bbdd0fadd61, 0xecb1ad8aeacdd58e,
    0xcfb11ead453994ba, 0x67de18eda5814af2, 0x81ceb32c4b43fcf4, 0x80eacf948770ced7,
    0xa2425ff75e14fc31, 0xa1258379a94d028d, 0xcad2f7f5359a3b3e, 0x096ee45813a04330,
    0xfd87b5f28300ca0d, 0x8bca9d6e188853fc, 0x9e74d1b791e07e48, 0x775ea264cf55347e,
    0xc612062576589dda, 0x95364afe032a819e, 0xf79687aed3eec551, 0x3a83ddbd83f52205,
    0x9abe14cd44753b52, 0xc4926a9672793543, 0xc16d9a0095928a27, 0x75b7053c0f178294,
    0xf1c90080baf72cb1, 0x5324c68b12dd6339, 0x971da05074da7bee, 0xd3f6fc16ebca5e04,
    0xbce5086492111aea, 0x88f4bb1ca6bcf585, 0xec1e4a7db69561a5, 0x2b31e9e3d06c32e6,
    0x9392ee8e921d5d07, 0x3aff322e62439fd0, 0xb877aa3236a4b449, 0x09befeb9fad487c3,
    0xe69594bec44de15b, 0x4c2ebe687989a9b4, 0x901d7cf73ab0acd9, 0x0f9d37014bf60a11,
    0xb424dc35095cd80f, 0x538484c19ef38c95, 0xe12e13424bb40e13, 0x2865a5f206b06fba,
    0x8cbccc096f5088cb, 0xf93f87b7442e45d4, 0xafebff0bcb24aafe, 0xf78f69a51539d749,
    0xdbe6fecebdedd5be, 0xb573440e5a884d1c, 0x89705f4136b4a597, 0x31680a88f8953031,
    0xabcc77118461cefc, 0xfdc20d2b36ba7c3e, 0xd6bf94d5e57a42bc, 0x3d32907604691b4d,
    0x8637bd05af6c69b5, 0xa63f9a49c2c1b110, 0xa7c5ac471b478423, 0x0fcf80dc33721d54,
    0xd1b71758e219652b, 0xd3c36113404ea4a9, 0x83126e978d4fdf3b, 0x645a1cac083126ea,
    0xa3d70a3d70a3d70a, 0x3d70a3d70a3d70a4, 0xcccccccccccccccc, 0xcccccccccccccccd,
    0x8000000000000000, 0x0000000000000000, 0xa000000000000000, 0x0000000000000000,
    0xc800000000000000, 0x0000000000000000, 0xfa00000000000000, 0x0000000000000000,
    0x9c40000000000000, 0x0000000000000000, 0xc350000000000000, 0x0000000000000000,
    0xf424000000000000, 0x0000000000000000, 0x9896800000000000, 0x0000000000000000,
    0xbebc200000000000, 0x0000000000000000, 0xee6b280000000000, 0x0000000000000000,
    0x9502f90000000000, 0x0000000000000000, 0xba43b74000000000, 0x0000000000000000,
    0xe8d4a51000000000, 0x0000000000000000, 0x9184e72a00000000, 0x0000000000000000,
    0xb5e620f480000000, 0x0000000000000000, 0xe35fa931a0000000, 0x0000000000000000,
    0x8e1bc9bf04000000, 0x0000000000000000, 0xb1a2bc2ec5000000, 0x0000000000000000,
    0xde0b6b3a76400000, 0x0000000000000000, 0x8ac7230489e80000, 0x0000000000000000,
    0xad78ebc5ac620000, 0x0000000000000000, 0xd8d726b7177a8000, 0x0000000000000000,
    0x878678326eac9000, 0x0000000000000000, 0xa968163f0a57b400, 0x0000000000000000,
    0xd3c21bcecceda100, 0x0000000000000000, 0x84595161401484a0, 0x0000000000000000,
    0xa56fa5b99019a5c8, 0x0000000000000000, 0xcecb8f27f4200f3a, 0x0000000000000000,
    0x813f3978f8940984, 0x4000000000000000, 0xa18f07d736b90be5, 0x5000000000000000,
    0xc9f2c9cd04674ede, 0xa400000000000000, 0xfc6f7c4045812296, 0x4d00000000000000,
    0x9dc5ada82b70b59d, 0xf020000000000000, 0xc5371912364ce305, 0x6c28000000000000,
    0xf684df56c3e01bc6, 0xc732000000000000, 0x9a130b963a6c115c, 0x3c7f400000000000,
    0xc097ce7bc90715b3, 0x4b9f100000000000, 0xf0bdc21abb48db20, 0x1e86d40000000000,
    0x96769950b50d88f4, 0x1314448000000000, 0xbc143fa4e250eb31, 0x17d955a000000000,
    0xeb194f8e1ae525fd, 0x5dcfab0800000000, 0x92efd1b8d0cf37be, 0x5aa1cae500000000,
    0xb7abc627050305ad, 0xf14a3d9e40000000, 0xe596b7b0c643c719, 0x6d9ccd05d0000000,
    0x8f7e32ce7bea5c6f, 0xe4820023a2000000, 0xb35dbf821ae4f38b, 0xdda2802c8a800000,
    0xe0352f62a19e306e, 0xd50b2037ad200000, 0x8c213d9da502de45, 0x4526f422cc340000,
    0xaf298d050e4395d6, 0x9670b12b7f410000, 0xdaf3f04651d47b4c, 0x3c0cdd765f114000,
    0x88d8762bf324cd0f, 0xa5880a69fb6ac800, 0xab0e93b6efee0053, 0x8eea0d047a457a00,
    0xd5d238a4abe98068, 0x72a4904598d6d880, 0x85a36366eb71f041, 0x47a6da2b7f864750,
    0xa70c3c40a64e6c51, 0x999090b65f67d924, 0xd0cf4b50cfe20765, 0xfff4b4e3f741cf6d,
    0x82818f1281ed449f, 0xbff8f10e7a8921a4, 0xa321f2d7226895c7, 0xaff72d52192b6a0d,
    0xcbea6f8ceb02bb39, 0x9bf4f8a69f764490, 0xfee50b7025c36a08, 0x02f236d04753d5b4,
    0x9f4f2726179a2245, 0x01d762422c946590, 0xc722f0ef9d80aad6, 0x424d3ad2b7b97ef5,
    0xf8ebad2b84e0d58b, 0xd2e0898765a7deb2, 0x9b934c3b330c8577, 0x63cc55f49f88eb2f,
    0xc2781f49ffcfa6d5, 0x3cbf6b71c76b25fb, 0xf316271c7fc3908a, 0x8bef464e3945ef7a,
    0x97edd871cfda3a56, 0x97758bf0e3cbb5ac, 0xbde94e8e43d0c8ec, 0x3d52eeed1cbea317,
    0xed63a231d4c4fb27, 0x4ca7aaa863ee4bdd, 0x945e455f24fb1cf8, 0x8fe8caa93e74ef6a,
    0xb975d6b6ee39e436, 0xb3e2fd538e122b44, 0xe7d34c64a9c85d44, 0x60dbbca87196b616,
    0x90e40fbeea1d3a4a, 0xbc8955e946fe31cd, 0xb51d13aea4a488dd, 0x6babab6398bdbe41,
    0xe264589a4dcdab14, 0xc696963c7eed2dd1, 0x8d7eb76070a08aec, 0xfc1e1de5cf543ca2,
    0xb0de65388cc8ada8, 0x3b25a55f43294bcb, 0xdd15fe86affad912, 0x49ef0eb713f39ebe,
    0x8a2dbf142dfcc7ab, 0x6e3569326c784337, 0xacb92ed9397bf996, 0x49c2c37f07965404,
    0xd7e77a8f87daf7fb, 0xdc33745ec97be906, 0x86f0ac99b4e8dafd, 0x69a028bb3ded71a3,
    0xa8acd7c0222311bc, 0xc40832ea0d68ce0c, 0xd2d80db02aabd62b, 0xf50a3fa490c30190,
    0x83c7088e1aab65db, 0x792667c6da79e0fa, 0xa4b8cab1a1563f52, 0x577001b891185938,
    0xcde6fd5e09abcf26, 0xed4c0226b55e6f86, 0x80b05e5ac60b6178, 0x544f8158315b05b4,
    0xa0dc75f1778e39d6, 0x696361ae3db1c721, 0xc913936dd571c84c, 0x03bc3a19cd1e38e9,
    0xfb5878494ace3a5f, 0x04ab48a04065c723, 0x9d174b2dcec0e47b, 0x62eb0d64283f9c76,
    0xc45d1df942711d9a, 0x3ba5d0bd324f8394, 0xf5746577930d6500, 0xca8f44ec7ee36479,
    0x9968bf6abbe85f20, 0x7e998b13cf4e1ecb, 0xbfc2ef456ae276e8, 0x9e3fedd8c321a67e,
    0xefb3ab16c59b14a2, 0xc5cfe94ef3ea101e, 0x95d04aee3b80ece5, 0xbba1f1d158724a12,
    0xbb445da9ca61281f, 0x2a8a6e45ae8edc97, 0xea1575143cf97226, 0xf52d09d71a3293bd,
    0x924d692ca61be758, 0x593c2626705f9c56, 0xb6e0c377cfa2e12e, 0x6f8b2fb00c77836c,
    0xe498f455c38b997a, 0x0b6dfb9c0f956447, 0x8edf98b59a373fec, 0x4724bd4189bd5eac,
    0xb2977ee300c50fe7, 0x58edec91ec2cb657, 0xdf3d5e9bc0f653e1, 0x2f2967b66737e3ed,
    0x8b865b215899f46c, 0xbd79e0d20082ee74, 0xae67f1e9aec07187, 0xecd8590680a3aa11,
    0xda01ee641a708de9, 0xe80e6f4820cc9495, 0x884134fe908658b2, 0x3109058d147fdcdd,
    0xaa51823e34a7eede, 0xbd4b46f0599fd415, 0xd4e5e2cdc1d1ea96, 0x6c9e18ac7007c91a,
    0x850fadc09923329e, 0x03e2cf6bc604ddb0, 0xa6539930bf6bff45, 0x84db8346b786151c,
    0xcfe87f7cef46ff16, 0xe612641865679a63, 0x81f14fae158c5f6e, 0x4fcb7e8f3f60c07e,
    0xa26da3999aef7749, 0xe3be5e330f38f09d, 0xcb090c8001ab551c, 0x5cadf5bfd3072cc5,
    0xfdcb4fa002162a63, 0x73d9732fc7c8f7f6, 0x9e9f11c4014dda7e, 0x2867e7fddcdd9afa,
    0xc646d63501a1511d, 0xb281e1fd541501b8, 0xf7d88bc24209a565, 0x1f225a7ca91a4226,
    0x9ae757596946075f, 0x3375788de9b06958, 0xc1a12d2fc3978937, 0x0052d6b1641c83ae,
    0xf209787bb47d6b84, 0xc0678c5dbd23a49a, 0x9745eb4d50ce6332, 0xf840b7ba963646e0,
    0xbd176620a501fbff, 0xb650e5a93bc3d898, 0xec5d3fa8ce427aff, 0xa3e51f138ab4cebe,
    0x93ba47c980e98cdf, 0xc66f336c36b10137, 0xb8a8d9bbe123f017, 0xb80b0047445d4184,
    0xe6d3102ad96cec1d, 0xa60dc059157491e5, 0x9043ea1ac7e41392, 0x87c89837ad68db2f,
    0xb454e4a179dd1877, 0x29babe4598c311fb, 0xe16a1dc9d8545e94, 0xf4296dd6fef3d67a,
    0x8ce2529e2734bb1d, 0x1899e4a65f58660c, 0xb01ae745b101e9e4, 0x5ec05dcff72e7f8f,
    0xdc21a1171d42645d, 0x76707543f4fa1f73, 0x899504ae72497eba, 0x6a06494a791c53a8,
    0xabfa45da0edbde69, 0x0487db9d17636892, 0xd6f8d7509292d603, 0x45a9d2845d3c42b6,
    0x865b86925b9bc5c2, 0x0b8a2392ba45a9b2, 0xa7f26836f282b732, 0x8e6cac7768d7141e,
    0xd1ef0244af2364ff, 0x3207d795430cd926, 0x8335616aed761f1f, 0x7f44e6bd49e807b8,
    0xa402b9c5a8d3a6e7, 0x5f16206c9c6209a6, 0xcd036837130890a1, 0x36dba887c37a8c0f,
    0x802221226be55a64, 0xc2494954da2c9789, 0xa02aa96b06deb0fd, 0xf2db9baa10b7bd6c,
    0xc83553c5c8965d3d, 0x6f92829494e5acc7, 0xfa42a8b73abbf48c, 0xcb772339ba1f17f9,
    0x9c69a97284b578d7, 0xff2a760414536efb, 0xc38413cf25e2d70d, 0xfef5138519684aba,
    0xf46518c2ef5b8cd1, 0x7eb258665fc25d69, 0x98bf2f79d5993802, 0xef2f773ffbd97a61,
    0xbeeefb584aff8603, 0xaafb550ffacfd8fa, 0xeeaaba2e5dbf6784, 0x95ba2a53f983cf38,
    0x952ab45cfa97a0b2, 0xdd945a747bf26183, 0xba756174393d88df, 0x94f971119aeef9e4,
    0xe912b9d1478ceb17, 0x7a37cd5601aab85d, 0x91abb422ccb812ee, 0xac62e055c10ab33a,
    0xb616a12b7fe617aa, 0x577b986b314d6009, 0xe39c49765fdf9d94, 0xed5a7e85fda0b80b,
    0x8e41ade9fbebc27d, 0x14588f13be847307, 0xb1d219647ae6b31c, 0x596eb2d8ae258fc8,
    0xde469fbd99a05fe3, 0x6fca5f8ed9aef3bb, 0x8aec23d680043bee, 0x25de7bb9480d5854,
    0xada72ccc20054ae9, 0xaf561aa79a10ae6a, 0xd910f7ff28069da4, 0x1b2ba1518094da04,
    0x87aa9aff79042286, 0x90fb44d2f05d0842, 0xa99541bf57452b28, 0x353a1607ac744a53,
    0xd3fa922f2d1675f2, 0x42889b8997915ce8, 0x847c9b5d7c2e09b7, 0x69956135febada11,
    0xa59bc234db398c25, 0x43fab9837e699095, 0xcf02b2c21207ef2e, 0x94f967e45e03f4bb,
    0x8161afb94b44f57d, 0x1d1be0eebac278f5, 0xa1ba1ba79e1632dc, 0x6462d92a69731732,
    0xca28a291859bbf93, 0x7d7b8f7503cfdcfe, 0xfcb2cb35e702af78, 0x5cda735244c3d43e,
    0x9defbf01b061adab, 0x3a0888136afa64a7, 0xc56baec21c7a1916, 0x088aaa1845b8fdd0,
    0xf6c69a72a3989f5b, 0x8aad549e57273d45, 0x9a3c2087a63f6399, 0x36ac54e2f678864b,
    0xc0cb28a98fcf3c7f, 0x84576a1bb416a7dd, 0xf0fdf2d3f3c30b9f, 0x656d44a2a11c51d5,
    0x969eb7c47859e743, 0x9f644ae5a4b1b325, 0xbc4665b596706114, 0x873d5d9f0dde1fee,
    0xeb57ff22fc0c7959, 0xa90cb506d155a7ea, 0x9316ff75dd87cbd8, 0x09a7f12442d588f2,
    0xb7dcbf5354e9bece, 0x0c11ed6d538aeb2f, 0xe5d3ef282a242e81, 0x8f1668c8a86da5fa,
    0x8fa475791a569d10, 0xf96e017d694487bc, 0xb38d92d760ec4455, 0x37c981dcc395a9ac,
    0xe070f78d3927556a, 0x85bbe253f47b1417, 0x8c469ab843b89562, 0x93956d7478ccec8e,
    0xaf58416654a6babb, 0x387ac8d1970027b2, 0xdb2e51bfe9d0696a, 0x06997b05fcc0319e,
    0x88fcf317f22241e2, 0x441fece3bdf81f03, 0xab3c2fddeeaad25a, 0xd527e81cad7626c3,
    0xd60b3bd56a5586f1, 0x8a71e223d8d3b074, 0x85c7056562757456, 0xf6872d5667844e49,
    0xa738c6bebb12d16c, 0xb428f8ac016561db, 0xd106f86e69d785c7, 0xe13336d701beba52,
    0x82a45b450226b39c, 0xecc0024661173473, 0xa34d721642b06084, 0x27f002d7f95d0190,
    0xcc20ce9bd35c78a5, 0x31ec038df7b441f4, 0xff290242c83396ce, 0x7e67047175a15271,
    0x9f79a169bd203e41, 0x0f0062c6e984d386, 0xc75809c42c684dd1, 0x52c07b78a3e60868,
    0xf92e0c3537826145, 0xa7709a56ccdf8a82, 0x9bbcc7a142b17ccb, 0x88a66076400bb691,
    0xc2abf989935ddbfe, 0x6acff893d00ea435, 0xf356f7ebf83552fe, 0x0583f6b8c4124d43,
    0x98165af37b2153de, 0xc3727a337a8b704a, 0xbe1bf1b059e9a8d6, 0x744f18c0592e4c5c,
    0xeda2ee1c7064130c, 0x1162def06f79df73, 0x9485d4d1c63e8be7, 0x8addcb5645ac2ba8,
    0xb9a74a0637ce2ee1, 0x6d953e2bd7173692, 0xe8111c87c5c1ba99, 0xc8fa8db6ccdd0437,
    0x910ab1d4db9914a0, 0x1d9c9892400a22a2, 0xb54d5e4a127f59c8, 0x2503beb6d00cab4b,
    0xe2a0b5dc971f303a, 0x2e44ae64840fd61d, 0x8da471a9de737e24, 0x5ceaecfed289e5d2,
    0xb10d8e1456105dad, 0x7425a83e872c5f47, 0xdd50f1996b947518, 0xd12f124e28f77719,
    0x8a5296ffe33cc92f, 0x82bd6b70d99aaa6f, 0xace73cbfdc0bfb7b, 0x636cc64d1001550b,
    0xd8210befd30efa5a, 0x3c47f7e05401aa4e, 0x8714a775e3e95c78, 0x65acfaec34810a71,
    0xa8d9d1535ce3b396, 0x7f1839a741a14d0d, 0xd31045a8341ca07c, 0x1ede48111209a050,
    0x83ea2b892091e44d, 0x934aed0aab460432, 0xa4e4b66b68b65d60, 0xf81da84d5617853f,
    0xce1de40642e3f4b9, 0x36251260ab9d668e, 0x80d2ae83e9ce78f3, 0xc1d72b7c6b426019,
    0xa1075a24e4421730, 0xb24cf65b8612f81f, 0xc94930ae1d529cfc, 0xdee033f26797b627,
    0xfb9b7cd9a4a7443c, 0x169840ef017da3b1, 0x9d412e0806e88aa5, 0x8e1f289560ee864e,
    0xc491798a08a2ad4e, 0xf1a6f2bab92a27e2, 0xf5b5d7ec8acb58a2, 0xae10af696774b1db,
    0x9991a6f3d6bf1765, 0xacca6da1e0a8ef29, 0xbff610b0cc6edd3f, 0x17fd090a58d32af3,
    0xeff394dcff8a948e, 0xddfc4b4cef07f5b0, 0x95f83d0a1fb69cd9, 0x4abdaf101564f98e,
    0xbb764c4ca7a4440f, 0x9d6d1ad41abe37f1, 0xea53df5fd18d5513, 0x84c86189216dc5ed,
    0x92746b9be2f8552c, 0x32fd3cf5b4e49bb4, 0xb7118682dbb66a77, 0x3fbc8c33221dc2a1,
    0xe4d5e82392a40515, 0x0fabaf3feaa5334a, 0x8f05b1163ba6832d, 0x29cb4d87f2a7400e,
    0xb2c71d5bca9023f8, 0x743e20e9ef511012, 0xdf78e4b2bd342cf6, 0x914da9246b255416,
    0x8bab8eefb6409c1a, 0x1ad089b6c2f7548e, 0xae9672aba3d0c320, 0xa184ac2473b529b1,
    0xda3c0f568cc4f3e8, 0xc9e5d72d90a2741e, 0x8865899617fb1871, 0x7e2fa67c7a658892,
    0xaa7eebfb9df9de8d, 0xddbb901b98feeab7, 0xd51ea6fa85785631, 0x552a74227f3ea565,
    0x8533285c936b35de, 0xd53a88958f87275f, 0xa67ff273b8460356, 0x8a892abaf368f137,
    0xd01fef10a657842c, 0x2d2b7569b0432d85, 0x8213f56a67f6b29b, 0x9c3b29620e29fc73,
    0xa298f2c501f45f42, 0x8349f3ba91b47b8f, 0xcb3f2f7642717713, 0x241c70a936219a73,
    0xfe0efb53d30dd4d7, 0xed238cd383aa0110, 0x9ec95d1463e8a506, 0xf4363804324a40aa,
    0xc67bb4597ce2ce48, 0xb143c6053edcd0d5, 0xf81aa16fdc1b81da, 0xdd94b7868e94050a,
    0x9b10a4e5e9913128, 0xca7cf2b4191c8326, 0xc1d4ce1f63f57d72, 0xfd1c2f611f63a3f0,
    0xf24a01a73cf2dccf, 0xbc633b39673c8cec, 0x976e41088617ca01, 0xd5be0503e085d813,
    0xbd49d14aa79dbc82, 0x4b2d8644d8a74e18, 0xec9c459d51852ba2, 0xddf8e7d60ed1219e,
    0x93e1ab8252f33b45, 0xcabb90e5c942b503, 0xb8da1662e7b00a17, 0x3d6a751f3b936243,
    0xe7109bfba19c0c9d, 0x0cc512670a783ad4, 0x906a617d450187e2, 0x27fb2b80668b24c5,
    0xb484f9dc9641e9da, 0xb1f9f660802dedf6, 0xe1a63853bbd26451, 0x5e7873f8a0396973,
    0x8d07e33455637eb2, 0xdb0b487b6423e1e8, 0xb049dc016abc5e5f, 0x91ce1a9a3d2cda62,
    0xdc5c5301c56b75f7, 0x7641a140cc7810fb, 0x89b9b3e11b6329ba, 0xa9e904c87fcb0a9d,
    0xac2820d9623bf429, 0x546345fa9fbdcd44, 0xd732290fbacaf133, 0xa97c177947ad4095,
    0x867f59a9d4bed6c0, 0x49ed8eabcccc485d, 0xa81f301449ee8c70, 0x5c68f256bfff5a74,
    0xd226fc195c6a2f8c, 0x73832eec6fff3111, 0x83585d8fd9c25db7, 0xc831fd53c5ff7eab,
    0xa42e74f3d032f525, 0xba3e7ca8b77f5e55, 0xcd3a1230c43fb26f, 0x28ce1bd2e55f35eb,
    0x80444b5e7aa7cf85, 0x7980d163cf5b81b3, 0xa0555e361951c366, 0xd7e105bcc332621f,
    0xc86ab5c39fa63440, 0x8dd9472bf3fefaa7, 0xfa856334878fc150, 0xb14f98f6f0feb951,
    0x9c935e00d4b9d8d2, 0x6ed1bf9a569f33d3, 0xc3b8358109e84f07, 0x0a862f80ec4700c8,
    0xf4a642e14c6262c8, 0xcd27bb612758c0fa, 0x98e7e9cccfbd7dbd, 0x8038d51cb897789c,
    0xbf21e44003acdd2c, 0xe0470a63e6bd56c3, 0xeeea5d5004981478, 0x1858ccfce06cac74,
    0x95527a5202df0ccb, 0x0f37801e0c43ebc8, 0xbaa718e68396cffd, 0xd30560258f54e6ba,
    0xe950df20247c83fd, 0x47c6b82ef32a2069, 0x91d28b7416cdd27e, 0x4cdc331d57fa5441,
    0xb6472e511c81471d, 0xe0133fe4adf8e952, 0xe3d8f9e563a198e5, 0x58180fddd97723a6,
    0x8e679c2f5e44ff8f, 0x570f09eaa7ea7648,
};

static int dae_eisel_lemire(uint64_t w, long q, double *out) {
    if (w == 0 || q < -342 || q > 308) return 0;
    int lz = __builtin_clzll(w);
    w <<= lz;
    const uint64_t *t = DAE_POW5 + 2 * (q + 342);
    unsigned __int128 first = (unsigned __int128)w * t[0];
    uint64_t hi = (uint64_t)(first >> 64), lo = (uint64_t)first;
    if ((hi & 0x1FF) == 0x1FF) {
        uint64_t second = (uint64_t)(((unsigned __int128)w * t[1]) >> 64);
        lo += second;
        if (second > lo) hi++;
    }
    int upper = (int)(hi >> 63), shift = upper + 9;
    uint64_t mantissa = hi >> shift;
    long power2 = ((((152170 + 65536) * q) >> 16) + 63) + upper - lz + 1023;
    if (power2 <= 0) return 0;
    if (lo <= 1 && q >= -4 && q <= 23 && (mantissa & 3) == 1 && (mantissa << shift) == hi) mantissa &= ~UINT64_C(1);
    mantissa += mantissa & 1;
    mantissa >>= 1;
    if (mantissa >= (UINT64_C(2) << 52)) {
        mantissa = UINT64_C(1) << 52;
        power2++;
    }
    mantissa &= ~(UINT64_C(1) << 52);
    if (power2 >= 0x7FF) return 0;
    uint64_t bits = mantissa | ((uint64_t)power2 << 52);
    memcpy(out, &bits, 8);
    return 1;
}
#else
static int dae_eisel_lemire(uint64_t w, long q, double *out) { (void)w; (void)q; (void)out; return 0; }
#endif

/* dae_numbers' loop over s[i..n) (i at a word): 1 with the count of numbers written to buf (int64 with ``integer``,
 * else float64), 0 where the text is not such numbers, -1 with an exception set, 2 where buf is full (``limit``
 * numbers written) before the run's end, with *i_out at the next word (the caller grows buf and goes on there).  With ``bounded`` 0 the caller has
 * made sure that s[n] is a byte that ends every loop here -- none of the digits, '.', 'e', 'E' and the blanks -- so
 * the digit and blank loops need not compare their position with n (a constant: the compiler makes one loop of
 * each). */
static inline __attribute__((always_inline)) int dae_scan(const unsigned char *s, Py_ssize_t i, Py_ssize_t n,
                                                          int integer, int bounded, char *buf, Py_ssize_t limit,
                                                          Py_ssize_t *count_out, Py_ssize_t *i_out) {
#define DAE_IN(q) (!bounded || (q) < n)
    Py_ssize_t count = 0;
    unsigned d;
    for (;;) {
        if (count == limit) {
            *count_out = count;
            *i_out = i;
            return 2;
        }
        Py_ssize_t p = i;
        int neg = 0;
        if (s[p] == '-' || s[p] == '+') neg = s[p++] == '-';
        Py_ssize_t first = p;
        if (integer) {  /* read_int's: at most 18 digits */
            uint64_t v = 0;
            while (DAE_IN(p) && (d = (unsigned)s[p] - '0') < 10) { v = v * 10 + d; p++; }
            if (p == first || p - first > 18) return 0;  /* (more digits: v is not used) */
            int64_t value = neg ? -(int64_t)v : (int64_t)v;
            memcpy(buf + 8 * count, &value, 8);
        } else {
            uint64_t m = 0;
            while (DAE_IN(p) && (d = (unsigned)s[p] - '0') < 10) { m = m * 10 + d; p++; }
            Py_ssize_t digits = p - first, frac = 0;  /* (a word may be longer than INT_MAX) */
            if (DAE_IN(p) && s[p] == '.') {
                p++;
                Py_ssize_t point = p;
                while (DAE_IN(p) && (d = (unsigned)s[p] - '0') < 10) { m = m * 10 + d; p++; }
                frac = p - point;
                digits += frac;
            }
            int plain = 1;
            long e = 0;
            if (DAE_IN(p) && (s[p] == 'e' || s[p] == 'E')) {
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
            double v;
            int whole = plain && digits > 0 && digits <= 19 && p - i <= MAX_WORD && (p == n || dae_space[s[p]]);
            if (whole && m <= (UINT64_C(1) << 53) && e10 >= -22 && e10 <= 22) {
                v = (double)m;
                v = e10 >= 0 ? v * POW10[e10] : v / POW10[-e10];
                if (neg) v = -v;
            } else if (whole && (m == 0 || dae_eisel_lemire(m, e10, &v))) {  /* correctly rounded: read_float's */
                if (m == 0) v = 0.0;
                if (neg) v = -v;
            } else {  /* more digits, a wider exponent, or not a number: read_float decides */
                p = i;
                int got = read_float(s, &p, n, &v);
                if (got != 1) return got;
            }
            memcpy(buf + 8 * count, &v, 8);
        }
        count++;
        i = p;
        while (DAE_IN(i) && dae_space[s[i]]) i++;
        if (i == n) break;
        if (i == p) return 0;  /* a number runs into another character */
    }
#undef DAE_IN
    *count_out = count;
    return 1;
}

static PyObject *dae_numbers(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer data;
    Py_ssize_t start, end;
    int integer;
    Py_ssize_t hint = -1;
    if (!PyArg_ParseTuple(args, "y*nnp|n", &data, &start, &end, &integer, &hint)) return NULL;
    PyObject *out = NULL;
    if (start < 0 || end > data.len || start > end) {
        PyErr_SetString(PyExc_ValueError, "dae_numbers: the range is outside the data");
        goto done;
    }
    if (!dae_space[' ']) dae_space[' '] = dae_space['\t'] = dae_space['\n'] = dae_space['\r'] = dae_space['\f'] =
        dae_space['\v'] = 1;  /* is_space's blanks */
    const unsigned char *s = (const unsigned char *)data.buf;
    Py_ssize_t n = end, i = start;
    /* room for every number the run can hold ((len + 1) / 2 words), or the hint (the file's count of them) where it
     * is no more: grown to the full room where the run holds more than the hint */
    Py_ssize_t cap = (n - i) / 2 + 1;
    Py_ssize_t room = hint >= 1 && hint < cap ? hint : cap;
    out = PyByteArray_FromStringAndSize(NULL, room * 8);
    if (!out) goto done;
    Py_ssize_t count = 0, more = 0;
    while (i < n && dae_space[s[i]]) i++;
    if (i == n) goto other;
    /* a run dae_strip cut ends before its element's end tag: '<' stops every loop, none compares with n */
    unsigned char after = n < data.len ? s[n] : '0';
    int stops = !is_digit(after) && after != '.' && after != 'e' && after != 'E' && !dae_space[after];
    int got;
    for (;;) {
        char *buf = PyByteArray_AS_STRING(out) + 8 * count;
        Py_ssize_t limit = room - count;
        got = stops ? (integer ? dae_scan(s, i, n, 1, 0, buf, limit, &more, &i)
                               : dae_scan(s, i, n, 0, 0, buf, limit, &more, &i))
                    : (integer ? dae_scan(s, i, n, 1, 1, buf, limit, &more, &i)
                               : dae_scan(s, i, n, 0, 1, buf, limit, &more, &i));
        count += more;
        if (got != 2) break;
        if (room == cap) { got = 0; break; }  /* (cannot be: cap numbers fill the run) */
        room = cap;  /* more numbers than the hint: room for all the run can hold */
        if (PyByteArray_Resize(out, room * 8) < 0) { Py_CLEAR(out); goto done; }
    }
    if (got < 0) { Py_CLEAR(out); goto done; }
    if (got == 0) goto other;
    if (count != room && PyByteArray_Resize(out, count * 8) < 0) Py_CLEAR(out);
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


/*   dae_folded(positions, tri, sizes[, points]) -> bytearray of F flags (1: the polygon's fan folds over itself), or None
 *
 * animkit/io/collada/geometry.py's ``fix_concave`` test (the reference: ``fan_normals`` and ``facing < -1e-9 *
 * scale``): positions a C-contiguous float64 (V, 3) buffer, tri a C-contiguous int64 (T, 3) buffer of the polygons'
 * fan triangles (vertex numbers, back to back in polygon order: polygon f's ntri = max(sizes[f] - 2, 0) rows), sizes
 * int64 (F,).  For every polygon of more than 3 corners (a triangle never folds: its normal is its own), each fan
 * triangle's normal n = (b - a) x (c - a) (the components as fan_normals writes them), their sum N in fan order
 * (np.bincount's), and the polygon is flagged where some fan has n . N (summed in component order, as np.einsum
 * does) < -1e-9 x |n| |N| (each length the sqrt of its squares summed in component order): the same operations
 * in the same order, so the same bits and the same flags.  With ``points`` (int64 (C,), the FBX reader's corners'
 * control points) tri's numbers are corners and a corner's position is positions[points[corner]]: the test of
 * fix_concave(positions[points], tri, sizes) without that gather.  None where the rows do not add up to T or a
 * number is outside 0 ... V - 1 (or a corner outside 0 ... C - 1, or its point outside 0 ... V - 1), or where a buffer
 * is not 8-byte aligned: the caller's NumPy path decides; TypeError / ValueError for other buffers. */

static PyObject *dae_folded(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer pos, tri, sizes, points = {0};
    if (!PyArg_ParseTuple(args, "y*y*y*|y*", &pos, &tri, &sizes, &points)) return NULL;
    PyObject *out = NULL;
    int declined = 0;  /* None: the NumPy path decides */
    if (pos.len % 24 || tri.len % 24 || sizes.len % 8 || points.len % 8) {
        PyErr_SetString(PyExc_ValueError, "dae_folded: (V, 3) float64, (T, 3) int64, (F,) and (C,) int64 buffers");
        goto done;
    }
    if (((uintptr_t)pos.buf | (uintptr_t)tri.buf | (uintptr_t)sizes.buf | (uintptr_t)points.buf) % 8) {
        declined = 1;  /* (a buffer not 8-byte aligned, read as doubles / int64 here) */
        goto done;
    }
    Py_ssize_t nv = pos.len / 24, nt = tri.len / 24, nf = sizes.len / 8, nc = points.len / 8, row = 0;
    const double *P = pos.buf;
    const int64_t *R = tri.buf, *S = sizes.buf, *C = points.buf;
    out = PyByteArray_FromStringAndSize(NULL, nf);
    if (!out) goto done;
    char *flag = PyByteArray_AS_STRING(out);
    memset(flag, 0, (size_t)nf);
    for (Py_ssize_t f = 0; f < nf; f++) {
        int64_t k = S[f] > 2 ? S[f] - 2 : 0;
        if (k > nt - row) { declined = 1; goto done; }
        if (S[f] > 3) {
            double F0 = 0.0, F1 = 0.0, F2 = 0.0;
            for (Py_ssize_t pass = 0; pass < 2; pass++) {
                for (Py_ssize_t t = row; t < row + k; t++) {
                    int64_t ia = R[3 * t], ib = R[3 * t + 1], ic = R[3 * t + 2];
                    if (C) {  /* corners -> their points */
                        if (ia < 0 || ia >= nc || ib < 0 || ib >= nc || ic < 0 || ic >= nc) { declined = 1; goto done; }
                        ia = C[ia], ib = C[ib], ic = C[ic];
                    }
                    if (ia < 0 || ia >= nv || ib < 0 || ib >= nv || ic < 0 || ic >= nv) { declined = 1; goto done; }
                    const double *a = P + 3 * ia, *b = P + 3 * ib, *c = P + 3 * ic;
                    double u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
                    double v0 = c[0] - a[0], v1 = c[1] - a[1], v2 = c[2] - a[2];
                    double n0 = u1 * v2 - u2 * v1, n1 = u2 * v0 - u0 * v2, n2 = u0 * v1 - u1 * v0;
                    if (pass == 0) {
                        F0 += n0;
                        F1 += n1;
                        F2 += n2;
                    } else {
                        double facing = n0 * F0;
                        facing += n1 * F1;
                        facing += n2 * F2;
                        double scale = sqrt(n0 * n0 + n1 * n1 + n2 * n2) * sqrt(F0 * F0 + F1 * F1 + F2 * F2);
                        if (facing < -1e-9 * scale) flag[f] = 1;
                    }
                }
            }
        }
        row += k;
    }
    declined = row != nt;
done:
    if (points.obj) PyBuffer_Release(&points);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&tri);
    PyBuffer_Release(&sizes);
    if (declined) {
        Py_XDECREF(out);
        Py_RETURN_NONE;
    }
    return out;
}


/*   dae_fan(sizes, total) -> bytearray of T x 3 int64 (the fan triangles), or None
 *
 * animkit/io/collada/geometry.py's ``_fan(sizes)[0]`` (the reference) for polygons of ``sizes`` (int64 (F,)) corners
 * packed back to back: polygon f, its first corner c = sizes[0] + ... + sizes[f - 1], gives max(sizes[f] - 2, 0)
 * triangles (c, c + 1, c + 2), (c, c + 2, c + 3) ...  None where a size is negative or the sizes do not add up to
 * ``total`` (the caller raises its error; the partial sums are compared with ``total`` as they grow, so none
 * overflows), where the triangles' bytes would pass PY_SSIZE_T_MAX (sizes no file's rows reach) or where the buffer
 * is not 8-byte aligned (the caller's NumPy path then); ValueError for
 * a buffer that is not whole int64 values or a negative total. */

static PyObject *dae_fan(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer sizes;
    Py_ssize_t total;
    if (!PyArg_ParseTuple(args, "y*n", &sizes, &total)) return NULL;
    PyObject *out = NULL;
    if (sizes.len % 8 || total < 0) {
        PyErr_SetString(PyExc_ValueError, "dae_fan: an int64 (F,) buffer and a total >= 0");
        goto done;
    }
    if ((uintptr_t)sizes.buf % 8) goto declined;  /* (not 8-byte aligned: not read as int64 here) */
    const int64_t *S = sizes.buf;
    Py_ssize_t nf = sizes.len / 8, sum = 0, nt = 0;
    for (Py_ssize_t f = 0; f < nf; f++) {
        if (S[f] < 0 || S[f] > total - sum) goto declined;
        sum += (Py_ssize_t)S[f];
        nt += S[f] > 2 ? (Py_ssize_t)S[f] - 2 : 0;
    }
    if (sum != total || nt > PY_SSIZE_T_MAX / 24) goto declined;  /* (nt <= total: the caller's rows) */
    out = PyByteArray_FromStringAndSize(NULL, nt * 24);
    if (!out) goto done;
    int64_t *T = (int64_t *)PyByteArray_AS_STRING(out);
    int64_t first = 0;
    for (Py_ssize_t f = 0; f < nf; f++) {
        for (int64_t k = 1; k + 1 < S[f]; k++) {
            T[0] = first;
            T[1] = first + k;
            T[2] = first + k + 1;
            T += 3;
        }
        first += S[f];
    }
    goto done;
declined:
    out = Py_None;
    Py_INCREF(out);
done:
    PyBuffer_Release(&sizes);
    return out;
}

/*   md5_mesh(text, max_slots_base, slots_per_record) -> (commandline, names, parents, joints, meshes)
 *                                                    -> None   when the fast path does not read the text
 *
 * A whole .md5mesh read in one pass over its tokens (walk_next: no token arrays), as animkit/io/md5/parse.py's ``_md5mesh``
 * (the reference) walks them, every record checked there as the reference checks it.  It reads a subset of
 * what the reference reads: anything the reference reports, and anything it reads in a less usual way (a key
 * given twice, an index or count not a plain integer of at most 9 digits, a str of more than one byte a
 * character), gives None and the caller's Python readers read (and report) the text.  Every count is checked
 * against the bytes left (a token takes one at least) before its arrays are allocated, every index against what
 * it indexes.
 *
 * commandline: str ("" when absent); names: list of str; parents: bytearray of J int64; joints: bytearray of
 * J x 6 float64 (position, orientation x y z); meshes: list of (shader, verts, tris, weights), the last three
 * bytearrays of 8-byte slots: verts V x (u, v float64, first weight, weight count int64), tris T x 3 int64,
 * weights W x (joint int64, bias, x, y, z float64).  ValueError for a limit outside 0..2**31 (the caller's
 * constants: parse.MAX_SLOTS_BASE, SLOTS_PER_RECORD). */

/* Whether the next token is of ``kind`` (read into w->t); 0 also at the end, for a text to leave and on error. */
static inline int walk_kind(Walk *w, int kind) { return walk_next(w) == MD5_TOKEN && w->t.kind == kind; }

/* Whether the current token w->t is the word ``word``. */
static int walk_word(const Walk *w, const char *word) {
    size_t len = strlen(word);
    return w->t.kind == T_WORD && (size_t)(w->t.end - w->t.start) == len && memcmp(w->s + w->t.start, word, len) == 0;
}

/* The next token as a plain integer of at least ``low``, or -1 (past the tokens, not one, below ``low``). */
static int64_t walk_integer(Walk *w, int64_t low) {
    if (!walk_kind(w, T_INTEGER)) return -1;
    int64_t v = (int64_t)w->t.value;
    return v >= low ? v : -1;
}

/* Whether ``count`` records of ``per`` tokens can be in the text left (a token takes a byte at least). */
static int walk_fits(const Walk *w, int64_t count, int64_t per) {
    return count <= (int64_t)(w->n - w->i) / per;
}

/* ``n`` numbers (kind 0 or 7) into out[0..n); 1, else 0 (walk_next's tokens, the usual number's value written
 * where it is read). */
static inline int walk_numbers(Walk *w, double *out, Py_ssize_t n) {
    const unsigned char *s = w->s;
    Py_ssize_t i = w->i, end = w->n;
    for (Py_ssize_t k = 0; k < n; k++) {
        while (i < end && (md5_class[s[i]] & C_SPACE)) i++;
        int integer;
        if (i < end && quick_number(s, &i, end, out + k, &integer)) continue;
        w->i = i;
        if (walk_next(w) != MD5_TOKEN || (w->t.kind != T_NUMBER && w->t.kind != T_INTEGER)) return 0;
        out[k] = w->t.value;
        i = w->i;
    }
    w->i = i;
    return 1;
}

/* A new bytearray of n items of 8 bytes (n checked against the tokens already: no overflow), NULL on error. */
static PyObject *walk_array(Py_ssize_t n, void **data) {
    PyObject *out = PyByteArray_FromStringAndSize(NULL, n * 8);
    if (out) *data = PyByteArray_AS_STRING(out);
    return out;
}

/* The string token w->t without its quotes, its bytes as Latin-1 characters (a new reference: of a str of one
 * byte a character, the str's own characters), NULL with an exception set. */
static PyObject *walk_string(const Walk *w) {
    return PyUnicode_DecodeLatin1((const char *)w->s + w->t.start + 1, w->t.end - w->t.start - 2, NULL);
}

/* ``num<what>s N`` then N records (``parse._block``), numbered 0..N-1, each of ``layout`` (a char a token: 'n' a
 * number (kind 0 or 7), 'i' a plain integer (kind 7), '(' ')' those, 'w' the word ``literal``): the ``columns``
 * of ``layout`` (digits, in order) into a new bytearray of N x len(columns) 8-byte slots, a float64 for an 'n'
 * column, an int64 for an 'i' one; *count N.  NULL where the reference would not read it so (no exception set),
 * or on error. */
static PyObject *walk_block(Walk *w, const char *layout, const char *literal, const char *columns, Py_ssize_t *count) {
    int64_t n = walk_integer(w, 0);
    Py_ssize_t width = (Py_ssize_t)strlen(layout), cols = (Py_ssize_t)strlen(columns);
    if (n < 0 || !walk_fits(w, n, width)) return NULL;
    Py_ssize_t slot[16];
    for (Py_ssize_t c = 0; c < width; c++) slot[c] = -1;
    for (Py_ssize_t c = 0; c < cols; c++) slot[columns[c] - '0'] = c;
    void *data = NULL;
    PyObject *out = walk_array((Py_ssize_t)n * cols, &data);
    if (!out) return NULL;
    char *row = data;
    for (int64_t r = 0; r < n; r++, row += 8 * cols) {
        for (Py_ssize_t c = 0; c < width; c++) {
            if (walk_next(w) != MD5_TOKEN) goto other;
            int k = w->t.kind, ok;
            switch (layout[c]) {
            case 'n': ok = k == T_NUMBER || k == T_INTEGER; break;
            case 'i': ok = k == T_INTEGER; break;
            case '(': ok = k == T_LPAREN; break;
            case ')': ok = k == T_RPAREN; break;
            default: ok = walk_word(w, literal); break;
            }
            if (!ok || (c == 1 && w->t.value != (double)r)) goto other;  /* vert / tri / weight r numbered r */
            if (slot[c] < 0) continue;
            if (layout[c] == 'i') {
                int64_t v = (int64_t)w->t.value;
                memcpy(row + 8 * slot[c], &v, 8);
            } else {
                memcpy(row + 8 * slot[c], &w->t.value, 8);
            }
        }
    }
    *count = (Py_ssize_t)n;
    return out;
other:
    Py_DECREF(out);
    return NULL;
}

static int64_t slot_int(const void *data, Py_ssize_t k) {
    int64_t v;
    memcpy(&v, (const char *)data + 8 * k, 8);
    return v;
}

static double slot_float(const void *data, Py_ssize_t k) {
    double v;
    memcpy(&v, (const char *)data + 8 * k, 8);
    return v;
}

/* One ``mesh { }`` block (``parse.read_mesh`` + ``parse._mesh``'s checks): a new (shader, verts, tris, weights)
 * tuple, verts V x (u, v, first weight, weight count), tris T x 3, weights W x (joint, bias, x, y, z) (the slots
 * of walk_block); NULL where the reference would not read it so (no exception set), or on error. */
static PyObject *walk_mesh(Walk *w, int64_t num_joints, int64_t slots_base, int64_t slots_per_record) {
    if (!walk_kind(w, T_LBRACE)) return NULL;
    Py_ssize_t nv = -1, nt = -1, nw = -1;
    PyObject *shader = NULL, *verts = NULL, *tris = NULL, *weights = NULL, *out = NULL;
    for (;;) {
        if (walk_next(w) != MD5_TOKEN) goto done;
        if (w->t.kind == T_RBRACE) break;
        if (walk_word(w, "shader") && !shader) {
            if (!walk_kind(w, T_STRING) || !(shader = walk_string(w))) goto done;
        } else if (walk_word(w, "numverts") && !verts) {
            if (!(verts = walk_block(w, "wi(nn)ii", "vert", "3467", &nv))) goto done;
        } else if (walk_word(w, "numtris") && !tris) {
            if (!(tris = walk_block(w, "wiiii", "tri", "234", &nt))) goto done;
        } else if (walk_word(w, "numweights") && !weights) {
            if (!(weights = walk_block(w, "wiin(nnn)", "weight", "23567", &nw))) goto done;
        } else {
            goto done;  /* an unknown key, a key given twice */
        }
    }
    if (!verts || !tris || !weights) goto done;
    const void *vd = PyByteArray_AS_STRING(verts), *td = PyByteArray_AS_STRING(tris);
    const void *wd = PyByteArray_AS_STRING(weights);
    for (Py_ssize_t t = 0; t < nt * 3; t++) {
        int64_t corner = slot_int(td, t);
        if (corner < 0 || corner >= nv) goto done;
    }
    int64_t most = 0;
    for (Py_ssize_t v = 0; v < nv; v++) {
        int64_t first = slot_int(vd, 4 * v + 2), count = slot_int(vd, 4 * v + 3);
        if (count < 1 || first < 0 || first > (nw > 0 ? nw - 1 : 0) || first + count > nw) goto done;
        if (count > most) most = count;
    }
    if (nv && (nv > INT64_MAX / most || nv * most > slots_base + slots_per_record * (nv + nw))) goto done;
    for (Py_ssize_t k = 0; k < nw; k++) {
        int64_t joint = slot_int(wd, 5 * k);
        if (joint < 0 || joint >= num_joints || slot_float(wd, 5 * k + 1) < 0) goto done;
    }
    if (!shader && !(shader = PyUnicode_FromStringAndSize("", 0))) goto done;
    out = PyTuple_Pack(4, shader, verts, tris, weights);
done:
    Py_XDECREF(shader);
    Py_XDECREF(verts);
    Py_XDECREF(tris);
    Py_XDECREF(weights);
    return out;
}

/* ``joints { "name" parent ( x y z ) ( qx qy qz ) ... }`` (``parse.read_joints``): names, parents and the 6
 * numbers of each joint into ``*names`` / ``*parents`` / ``*values`` (new references); 0 where the reference
 * would not read it so, -1 on error. */
static int walk_joints(Walk *w, int64_t count, PyObject **names, PyObject **parents,
                       PyObject **values) {
    if (!walk_kind(w, T_LBRACE) || !walk_fits(w, count, 12)) return 0;
    void *pd = NULL, *vd = NULL;
    if (!(*names = PyList_New((Py_ssize_t)count)) || !(*parents = walk_array((Py_ssize_t)count, &pd)) ||
        !(*values = walk_array((Py_ssize_t)count * 6, &vd))) {
        return -1;
    }
    int64_t *p = pd;
    double *x = vd;
    for (int64_t r = 0; r < count; r++, x += 6) {
        if (!walk_kind(w, T_STRING)) return 0;
        PyObject *name = walk_string(w);
        if (!name) return -1;
        PyList_SET_ITEM(*names, r, name);
        if (!walk_kind(w, T_INTEGER)) return 0;
        p[r] = (int64_t)w->t.value;
        if (p[r] < -1 || p[r] >= r) return 0;  /* parents come first */
        if (!walk_kind(w, T_LPAREN) || !walk_numbers(w, x, 3) || !walk_kind(w, T_RPAREN) ||
            !walk_kind(w, T_LPAREN) || !walk_numbers(w, x + 3, 3) || !walk_kind(w, T_RPAREN)) {
            return 0;
        }
    }
    return walk_kind(w, T_RBRACE) ? 1 : 0;
}

static PyObject *md5_mesh(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *text;
    long long slots_base, slots_per_record;
    if (!PyArg_ParseTuple(args, "OLL", &text, &slots_base, &slots_per_record)) return NULL;
    if (slots_base < 0 || slots_base > INT32_MAX + 1LL || slots_per_record < 0 || slots_per_record > INT32_MAX + 1LL) {
        /* 0..2**31 each: slots_base + slots_per_record x (verts + weights) then fits int64 (counts <= 10**9) */
        PyErr_SetString(PyExc_ValueError, "md5_mesh: the influence slot limits must be in 0..2**31");
        return NULL;
    }
    Walk w = {NULL, 0, 0, {0}};
    int got_text = text_bytes(text, "md5_mesh", 1, &w.s, &w.n);
    if (got_text < 0) return NULL;
    if (got_text == 0) Py_RETURN_NONE;
    PyObject *commandline = NULL, *names = NULL, *parents = NULL, *values = NULL, *meshes = NULL, *out = NULL;
    /* MD5Version 10, then the keys in any order (``parse._md5mesh``) */
    if (!(walk_next(&w) == MD5_TOKEN && walk_word(&w, "MD5Version")) || walk_integer(&w, 0) != 10) goto done;
    int64_t num_joints = -1, num_meshes = -1;
    if (!(meshes = PyList_New(0))) goto done;
    int got;
    while ((got = walk_next(&w)) == MD5_TOKEN) {
        if (walk_word(&w, "commandline") && !commandline) {
            if (!walk_kind(&w, T_STRING) || !(commandline = walk_string(&w))) goto done;
        } else if (walk_word(&w, "numJoints") && num_joints < 0) {
            if ((num_joints = walk_integer(&w, 1)) < 0) goto done;
        } else if (walk_word(&w, "numMeshes") && num_meshes < 0) {
            if ((num_meshes = walk_integer(&w, 0)) < 0) goto done;
        } else if (walk_word(&w, "joints") && num_joints > 0 && !names) {
            if (walk_joints(&w, num_joints, &names, &parents, &values) <= 0) goto done;
        } else if (walk_word(&w, "mesh") && names) {
            if (num_meshes >= 0 && PyList_GET_SIZE(meshes) >= num_meshes) goto done;
            PyObject *mesh = walk_mesh(&w, num_joints, slots_base, slots_per_record);
            int added = mesh ? PyList_Append(meshes, mesh) : -1;
            Py_XDECREF(mesh);
            if (added < 0) goto done;
        } else {
            goto done;  /* what the reference reports, or a key it reads again (the last one counts there) */
        }
    }
    if (got != MD5_END || !names || (num_meshes >= 0 && PyList_GET_SIZE(meshes) != num_meshes)) goto done;
    if (!commandline && !(commandline = PyUnicode_FromStringAndSize("", 0))) goto done;
    out = PyTuple_Pack(5, commandline, names, parents, values, meshes);
done:
    Py_XDECREF(commandline);
    Py_XDECREF(names);
    Py_XDECREF(parents);
    Py_XDECREF(values);
    Py_XDECREF(meshes);
    if (!out && !PyErr_Occurred()) Py_RETURN_NONE;
    return out;
}


/*   md5_anim(text) -> (commandline, frame_rate, num_frames, names, hierarchy, bounds, base, frames)
 *                  -> None   when the fast path does not read the text
 *
 * A whole .md5anim read in one pass over its tokens (walk_next: no token arrays), as animkit/io/md5/parse.py's
 * ``_md5anim`` (the reference) reads it, every record checked as the reference checks it.  It reads a subset of
 * what the reference reads: anything the reference reports, and anything it reads in a less usual way (a key
 * given twice, a count, index or frame number not a plain integer of at most 9 digits, a str of more than one
 * byte a character), gives None and the caller's Python readers read (and report) the text.  Every count is
 * checked against the bytes left (a token takes at least one) before its array is allocated.
 *
 * commandline: str ("" when absent); frame_rate, num_frames (F): int; names: list of str; hierarchy: bytearray of J x 3 int64
 * (parent, flags, start index); bounds: bytearray of F x 6 float64 (min, max), None when the file has no bounds
 * block; base: bytearray of J x 6 float64 (position, orientation x y z); frames: bytearray of F x C float64. */

/* ``{ ( a b c ) ( d e f ) ... }`` (``parse._vectors``): ``count`` records into a new bytearray of count x 6 float64;
 * NULL where the reference would not read it so (no exception set), or on error. */
static PyObject *anim_vectors(Walk *w, int64_t count) {
    if (!walk_kind(w, T_LBRACE) || !walk_fits(w, count, 8)) return NULL;
    void *data = NULL;
    PyObject *out = walk_array((Py_ssize_t)count * 6, &data);
    if (!out) return NULL;
    double *v = data;
    for (int64_t r = 0; r < count; r++, v += 6) {
        if (!walk_kind(w, T_LPAREN) || !walk_numbers(w, v, 3) || !walk_kind(w, T_RPAREN) ||
            !walk_kind(w, T_LPAREN) || !walk_numbers(w, v + 3, 3) || !walk_kind(w, T_RPAREN)) {
            Py_DECREF(out);
            return NULL;
        }
    }
    if (!walk_kind(w, T_RBRACE)) { Py_DECREF(out); return NULL; }
    return out;
}

/* ``hierarchy { "name" parent flags startIndex ... }`` (``parse._hierarchy``): names (a list of str) and a
 * bytearray of count x 3 int64 into *names / *values (new references); 0 where the reference would not read it
 * so, -1 on error. */
static int anim_hierarchy(Walk *w, int64_t count, int64_t components, PyObject **names,
                          PyObject **values) {
    if (!walk_kind(w, T_LBRACE) || !walk_fits(w, count, 4)) return 0;
    void *data = NULL;
    if (!(*names = PyList_New((Py_ssize_t)count)) || !(*values = walk_array((Py_ssize_t)count * 3, &data))) return -1;
    int64_t *v = data;
    for (int64_t r = 0; r < count; r++, v += 3) {
        if (!walk_kind(w, T_STRING)) return 0;
        PyObject *name = walk_string(w);
        if (!name) return -1;
        PyList_SET_ITEM(*names, r, name);
        for (int c = 0; c < 3; c++) {
            if (!walk_kind(w, T_INTEGER)) return 0;
            v[c] = (int64_t)w->t.value;
        }
        int64_t used = 0;
        for (int bit = 0; bit < 6; bit++) used += (v[1] >> bit) & 1;
        if (v[0] < -1 || v[0] >= r || v[1] < 0 || v[1] > 63) return 0;  /* parents first, flags 0..63 */
        if (used > 0 && (v[2] < 0 || v[2] + used > components)) return 0;  /* its components in the frame */
    }
    return walk_kind(w, T_RBRACE) ? 1 : 0;
}

/* All ``frame i { C numbers }`` blocks (``parse._frames``), the first ``frame`` word read: a new bytearray of
 * count x components float64; NULL where the reference would not read them so (no exception set), or on error. */
static PyObject *anim_frames(Walk *w, int64_t count, int64_t components) {
    if (!walk_fits(w, count, components + 4)) return NULL;
    void *data = NULL;
    PyObject *out = walk_array((Py_ssize_t)(count * components), &data);
    if (!out) return NULL;
    double *v = data;
    for (int64_t r = 0; r < count; r++, v += components) {
        if ((r > 0 && !(walk_next(w) == MD5_TOKEN && walk_word(w, "frame"))) || walk_integer(w, 0) != r ||
            !walk_kind(w, T_LBRACE) || !walk_numbers(w, v, (Py_ssize_t)components) || !walk_kind(w, T_RBRACE)) {
            Py_DECREF(out);
            return NULL;
        }
    }
    return out;
}

static PyObject *md5_anim(PyObject *self, PyObject *text) {
    (void)self;
    Walk w = {NULL, 0, 0, {0}};
    int got_text = text_bytes(text, "md5_anim", 1, &w.s, &w.n);
    if (got_text < 0) return NULL;
    if (got_text == 0) Py_RETURN_NONE;
    PyObject *commandline = NULL, *names = NULL, *hierarchy = NULL, *bounds = NULL, *base = NULL, *frames = NULL;
    PyObject *out = NULL;
    /* MD5Version 10, then the keys in any order (``parse._md5anim``) */
    if (!(walk_next(&w) == MD5_TOKEN && walk_word(&w, "MD5Version")) || walk_integer(&w, 0) != 10) goto done;
    static const char *const heads[4] = {"numFrames", "numJoints", "frameRate", "numAnimatedComponents"};
    int64_t head[4] = {-1, -1, -1, -1};  /* numFrames, numJoints, frameRate >= 1, numAnimatedComponents >= 0 */
    int got;
    while ((got = walk_next(&w)) == MD5_TOKEN) {
        int known = -1;
        for (int k = 0; k < 4 && known < 0; k++) known = walk_word(&w, heads[k]) ? k : -1;
        int all = head[0] >= 0 && head[1] >= 0 && head[2] >= 0 && head[3] >= 0;
        if (known >= 0 && head[known] < 0) {
            if ((head[known] = walk_integer(&w, known < 3 ? 1 : 0)) < 0) goto done;
        } else if (walk_word(&w, "commandline") && !commandline) {
            if (!walk_kind(&w, T_STRING) || !(commandline = walk_string(&w))) goto done;
        } else if (all && walk_word(&w, "hierarchy") && !names) {
            if (anim_hierarchy(&w, head[1], head[3], &names, &hierarchy) <= 0) goto done;
        } else if (all && walk_word(&w, "bounds") && !bounds) {
            if (!(bounds = anim_vectors(&w, head[0]))) goto done;
        } else if (all && walk_word(&w, "baseframe") && !base) {
            if (!(base = anim_vectors(&w, head[1]))) goto done;
        } else if (all && walk_word(&w, "frame") && !frames) {
            if (!(frames = anim_frames(&w, head[0], head[3]))) goto done;
        } else {
            goto done;  /* what the reference reports, or a key it reads again (the last one counts there) */
        }
    }
    if (got != MD5_END || !names || !base || !frames || head[3] > 6 * head[1]) goto done;
    if (!commandline && !(commandline = PyUnicode_FromStringAndSize("", 0))) goto done;
    out = Py_BuildValue("(OLLOOOOO)", commandline, (long long)head[2], (long long)head[0], names, hierarchy, bounds ? bounds : Py_None,
                        base, frames);
done:
    Py_XDECREF(commandline);
    Py_XDECREF(names);
    Py_XDECREF(hierarchy);
    Py_XDECREF(bounds);
    Py_XDECREF(base);
    Py_XDECREF(frames);
    if (!out && !PyErr_Occurred()) Py_RETURN_NONE;
    return out;
}


/*   md5_tracks(flags, starts, base, frames, num_frames, moving_t, moving_r, still_r) -> True, or None
 *
 * The key blocks of an md5anim clip (animkit/io/md5/convert.py's ``animation``, the reference: ``frame_components``
 * then ``complete_quat``) in one pass.  flags, starts: J int64 (the hierarchy); base: J x 6 float64 (the base
 * frame); frames: num_frames (F) x C float64.  Written: moving_t, A x F x 3 float32, and moving_r, A x F x 4 float32,
 * the translations and completed rotations of the A joints with flags (in joint order) in every frame (the base
 * frame with the animated components put in, read from the joint's start index in the order Tx Ty Tz Qx Qy Qz);
 * still_r, J x 4 float64, the completed rotation of every joint's base frame.  Each quaternion is computed with the
 * operations of ``complete_quat`` in its order (np.sum and np.add.reduce of 3 and 4 terms add left to right), so
 * the values are the reference's to the bit.  None (nothing written) where the sizes do not fit or a component
 * lies outside the frame: the caller's NumPy path then runs. */

static void md5_quat(double x, double y, double z, double *q) {
    double rest = 1.0 - ((x * x + y * y) + z * z);
    double w = -sqrt(rest < 0.0 ? 0.0 : rest);
    double n = sqrt(((x * x + y * y) + z * z) + w * w);
    q[0] = x / n, q[1] = y / n, q[2] = z / n, q[3] = w / n;
}

static PyObject *md5_tracks(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer b[7];
    Py_ssize_t num_frames;
    if (!PyArg_ParseTuple(args, "y*y*y*y*nw*w*w*", &b[0], &b[1], &b[2], &b[3], &num_frames, &b[4], &b[5], &b[6])) {
        return NULL;
    }
    PyObject *out = Py_None;
    const int64_t *flags = b[0].buf, *starts = b[1].buf;
    const double *base = b[2].buf, *frames = b[3].buf;
    float *moving_t = b[4].buf, *moving_r = b[5].buf;
    double *still_r = b[6].buf;
    Py_ssize_t joints = b[0].len / 8, animated = 0;
    /* (num_frames past PY_SSIZE_T_MAX / 8: 8 x num_frames would wrap, to 0 for 2**61) */
    if (num_frames < 1 || num_frames > PY_SSIZE_T_MAX / 8 || b[0].len % 8 || b[1].len != b[0].len ||
        b[2].len != joints * 48 || b[3].len % (8 * num_frames) ||
        b[6].len != joints * 32) {
        goto done;
    }
    Py_ssize_t components = b[3].len / 8 / num_frames;
    for (Py_ssize_t j = 0; j < joints; j++) {
        if (flags[j] < 0 || flags[j] > 63) goto done;
        if (!flags[j]) continue;
        animated++;
        int64_t used = 0;
        for (int k = 0; k < 6; k++) used += (flags[j] >> k) & 1;
        if (starts[j] < 0 || starts[j] > (int64_t)components - used) goto done;
    }
    Py_ssize_t keys = b[4].len / 12;  /* A x F, compared by division (no product to overflow) */
    if (b[4].len % 12 || b[5].len % 16 || b[5].len / 16 != keys ||
        (animated ? keys % animated || keys / animated != num_frames : keys != 0)) {
        goto done;
    }
    for (Py_ssize_t j = 0, a = 0; j < joints; j++) {
        const double *row = base + 6 * j;
        md5_quat(row[3], row[4], row[5], still_r + 4 * j);
        if (!flags[j]) continue;
        Py_ssize_t column[6];
        for (int k = 0, next = 0; k < 6; k++) column[k] = (flags[j] >> k) & 1 ? (Py_ssize_t)starts[j] + next++ : -1;
        float *t = moving_t + a * num_frames * 3, *r = moving_r + a * num_frames * 4;
        for (Py_ssize_t f = 0; f < num_frames; f++, t += 3, r += 4) {
            const double *frame = frames + f * components;
            double c[6], q[4];
            for (int k = 0; k < 6; k++) c[k] = column[k] < 0 ? row[k] : frame[column[k]];
            md5_quat(c[3], c[4], c[5], q);
            for (int k = 0; k < 3; k++) t[k] = (float)c[k];
            for (int k = 0; k < 4; k++) r[k] = (float)q[k];
        }
        a++;
    }
    out = Py_True;
done:
    for (int k = 0; k < 7; k++) PyBuffer_Release(&b[k]);
    Py_INCREF(out);
    return out;
}


/* The vector v turned by the unit quaternion q (xyzw), as ``transforms.quat_rotate`` turns it: v + w t + u x t,
 * t = 2 u x v, each sum left to right. */
static void md5_turn(const double *q, const double *v, double *out) {
    double t[3] = {2.0 * (q[1] * v[2] - q[2] * v[1]), 2.0 * (q[2] * v[0] - q[0] * v[2]), 2.0 * (q[0] * v[1] - q[1] * v[0])};
    double ut[3] = {q[1] * t[2] - q[2] * t[1], q[2] * t[0] - q[0] * t[2], q[0] * t[1] - q[1] * t[0]};
    for (int c = 0; c < 3; c++) out[c] = (v[c] + q[3] * t[c]) + ut[c];
}

/*   md5_skin(meshes, joint_pos, joint_quat, positions, normals, joints, weights, indices) -> True, or None
 *
 * The bind pose of md5 meshes (animkit/io/md5/convert.py's ``skin_group``: ``skin_arrays`` and ``vertex_normals``
 * over the meshes' records put end to end, the reference) in one pass.  meshes: a list of (start, count, tris,
 * joint, bias, offset) of each mesh, any strides: start, count V int64 (each vertex's weight range in the mesh's
 * weights); tris T x 3 int64 (its vertices, in file order); joint W int64, bias W float64, offset W x 3 float64
 * (its weights).  joint_pos J x 3 and joint_quat J x 4 float64 (object space, xyzw).  Written, the meshes' rows end
 * to end: positions and normals, V x 3 float64; joints (int64) and weights (float64), V x K, K the influence slots
 * a vertex; indices, T x 3 int64, each triangle's corners 0, 2, 1 (counter-clockwise).  Each weight's point is
 * its joint's position plus the offset turned as ``quat_rotate`` turns it; a vertex's position is the sum over its
 * K slots of bias x point (an unused slot: bias 0 and the point of the first mesh's weight 0, as the reference
 * gathers it); its weights the biases over their sum (all 0: equal shares); its normal the sum of the cross
 * products of its mesh's faces around it, in corner order, over its length (+Z where that is not over 1e-30).  Every
 * sum is made left to right from +0, as NumPy makes them for these shapes (einsum, np.sum over at most 7 terms,
 * np.bincount), so the values are the reference's to the bit.  None (nothing written) where an array is not what
 * it should be, an index or weight range points outside its mesh, K is over 7 or less than a vertex's weight count:
 * the caller's NumPy path then runs. */

/* A 1-D (cols 0) or 2-D (N x cols) array of 8-byte items of ``kind`` ('f' float64, 'i' int64), any strides. */
typedef struct {
    Py_buffer view;
    int taken;
    Py_ssize_t rows, step, col;
} Strided;

static int strided_take(PyObject *obj, char kind, int cols, Strided *a) {
    if (PyObject_GetBuffer(obj, &a->view, PyBUF_STRIDES | PyBUF_FORMAT) < 0) { PyErr_Clear(); return 0; }
    a->taken = 1;
    const char *f = a->view.format ? a->view.format : "B";
    while (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = a->view.itemsize == 8 && (kind == 'f' ? *f == 'd' : (*f == 'l' || *f == 'q')) && f[1] == '\0' &&
             a->view.ndim == (cols ? 2 : 1) && (!cols || a->view.shape[1] == cols);
    if (!ok) return 0;
    a->rows = a->view.shape[0];
    a->step = a->view.strides[0];
    a->col = cols ? a->view.strides[1] : 0;
    return 1;
}

static inline int64_t strided_int(const Strided *a, Py_ssize_t r, Py_ssize_t c) {
    int64_t v;
    memcpy(&v, (const char *)a->view.buf + r * a->step + c * a->col, 8);
    return v;
}

static inline double strided_float(const Strided *a, Py_ssize_t r, Py_ssize_t c) {
    double v;
    memcpy(&v, (const char *)a->view.buf + r * a->step + c * a->col, 8);
    return v;
}

enum { SKIN_START, SKIN_COUNT, SKIN_TRIS, SKIN_JOINT, SKIN_BIAS, SKIN_OFFSET, SKIN_ARRAYS };

static PyObject *md5_skin(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *meshes;
    Py_buffer b[7];
    if (!PyArg_ParseTuple(args, "O!y*y*w*w*w*w*w*", &PyList_Type, &meshes, &b[0], &b[1], &b[2], &b[3], &b[4], &b[5],
                          &b[6])) {
        return NULL;
    }
    PyObject *out = Py_None;
    Py_ssize_t nm = PyList_GET_SIZE(meshes);
    Strided *m = PyMem_Calloc((size_t)(nm ? nm : 1) * SKIN_ARRAYS, sizeof(Strided));
    double *points = NULL;
    if (!m) { out = PyErr_NoMemory(); goto done; }
    static const char kinds[SKIN_ARRAYS] = {'i', 'i', 'i', 'i', 'f', 'f'};
    static const int cols[SKIN_ARRAYS] = {0, 0, 3, 0, 0, 3};
    Py_ssize_t nv = 0, nt = 0, nw = 0;
    for (Py_ssize_t k = 0; k < nm; k++) {
        PyObject *mesh = PyList_GET_ITEM(meshes, k);
        if (!PyTuple_Check(mesh) || PyTuple_GET_SIZE(mesh) != SKIN_ARRAYS) goto done;
        Strided *a = m + k * SKIN_ARRAYS;
        for (int c = 0; c < SKIN_ARRAYS; c++) {
            if (!strided_take(PyTuple_GET_ITEM(mesh, c), kinds[c], cols[c], a + c)) goto done;
        }
        if (a[SKIN_COUNT].rows != a[SKIN_START].rows || a[SKIN_BIAS].rows != a[SKIN_JOINT].rows ||
            a[SKIN_OFFSET].rows != a[SKIN_JOINT].rows) {
            goto done;
        }
        const Py_ssize_t most = PY_SSIZE_T_MAX / 64;  /* the sums and their byte sizes fit (zero-stride arrays: any rows) */
        if (a[SKIN_START].rows > most - nv || a[SKIN_TRIS].rows > most - nt || a[SKIN_JOINT].rows > most - nw) goto done;
        nv += a[SKIN_START].rows, nt += a[SKIN_TRIS].rows, nw += a[SKIN_JOINT].rows;
    }
    const double *jpos = b[0].buf, *jquat = b[1].buf;
    double *positions = b[2].buf, *normals = b[3].buf, *weights = b[5].buf;
    int64_t *joints = b[4].buf, *indices = b[6].buf;
    Py_ssize_t nj = b[0].len / 24;
    if (!nv || b[0].len % 24 || b[1].len / 32 != nj || b[1].len % 32 || b[2].len / 24 != nv || b[2].len % 24 ||
        b[3].len != b[2].len || b[5].len != b[4].len || b[4].len % (8 * nv) || b[6].len / 24 != nt || b[6].len % 24) {
        goto done;
    }
    Py_ssize_t slots = b[4].len / 8 / nv;
    if (slots < 1 || slots > 7) goto done;
    for (Py_ssize_t k = 0; k < nm; k++) {  /* every index inside its mesh */
        const Strided *a = m + k * SKIN_ARRAYS;
        for (Py_ssize_t v = 0; v < a[SKIN_START].rows; v++) {
            int64_t first = strided_int(a + SKIN_START, v, 0), count = strided_int(a + SKIN_COUNT, v, 0);
            if (count < 1 || count > slots || first < 0 || first > (int64_t)a[SKIN_JOINT].rows - count) goto done;
        }
        for (Py_ssize_t w = 0; w < a[SKIN_JOINT].rows; w++) {
            int64_t joint = strided_int(a + SKIN_JOINT, w, 0);
            if (joint < 0 || joint >= nj) goto done;
        }
        for (Py_ssize_t t = 0; t < a[SKIN_TRIS].rows; t++) {
            for (int c = 0; c < 3; c++) {
                int64_t corner = strided_int(a + SKIN_TRIS, t, c);
                if (corner < 0 || corner >= a[SKIN_START].rows) goto done;
            }
        }
    }
    if (!(points = PyMem_Malloc((size_t)nw * 3 * sizeof(double)))) { out = PyErr_NoMemory(); goto done; }
    for (Py_ssize_t k = 0, at = 0; k < nm; k++) {  /* joint position + the offset turned: v + w t + u x t, t = 2 u x v */
        const Strided *a = m + k * SKIN_ARRAYS;
        for (Py_ssize_t w = 0; w < a[SKIN_JOINT].rows; w++, at++) {
            int64_t joint = strided_int(a + SKIN_JOINT, w, 0);
            double o[3] = {strided_float(a + SKIN_OFFSET, w, 0), strided_float(a + SKIN_OFFSET, w, 1),
                           strided_float(a + SKIN_OFFSET, w, 2)}, turned[3];
            md5_turn(jquat + 4 * joint, o, turned);
            for (int c = 0; c < 3; c++) points[3 * at + c] = jpos[3 * joint + c] + turned[c];
        }
    }
    for (Py_ssize_t k = 0, v0 = 0, w0 = 0, t0 = 0; k < nm; k++) {
        const Strided *a = m + k * SKIN_ARRAYS;
        for (Py_ssize_t r = 0; r < a[SKIN_START].rows; r++) {
            Py_ssize_t v = v0 + r;
            int64_t first = strided_int(a + SKIN_START, r, 0), count = strided_int(a + SKIN_COUNT, r, 0);
            double sum[3] = {0.0, 0.0, 0.0}, total = 0.0, share[7];
            for (Py_ssize_t s = 0; s < slots; s++) {
                int used = s < count;
                Py_ssize_t at = used ? w0 + (Py_ssize_t)(first + s) : 0;  /* (the first mesh's weight 0) */
                double weight = used ? strided_float(a + SKIN_BIAS, (Py_ssize_t)(first + s), 0) : 0.0;
                for (int c = 0; c < 3; c++) sum[c] += weight * points[3 * at + c];
                total += weight;
                share[s] = weight;
                joints[v * slots + s] = used ? strided_int(a + SKIN_JOINT, (Py_ssize_t)(first + s), 0) : 0;
            }
            for (int c = 0; c < 3; c++) positions[3 * v + c] = sum[c];
            for (Py_ssize_t s = 0; s < slots; s++) {
                weights[v * slots + s] = total > 0 ? share[s] / total : (s < count ? 1.0 / (double)count : 0.0);
            }
        }
        for (Py_ssize_t t = 0; t < a[SKIN_TRIS].rows; t++) {  /* corners 0, 2, 1 */
            int64_t *corner = indices + 3 * (t0 + t);
            corner[0] = strided_int(a + SKIN_TRIS, t, 0), corner[1] = strided_int(a + SKIN_TRIS, t, 2);
            corner[2] = strided_int(a + SKIN_TRIS, t, 1);
        }
        v0 += a[SKIN_START].rows, w0 += a[SKIN_JOINT].rows, t0 += a[SKIN_TRIS].rows;
    }
    memset(normals, 0, (size_t)nv * 3 * sizeof(double));
    for (Py_ssize_t k = 0, v0 = 0, t0 = 0; k < nm; k++) {
        const Strided *a = m + k * SKIN_ARRAYS;
        for (Py_ssize_t t = t0; t < t0 + a[SKIN_TRIS].rows; t++) {
            const int64_t *corner = indices + 3 * t;
            const double *p0 = positions + 3 * (v0 + corner[0]), *p1 = positions + 3 * (v0 + corner[1]);
            const double *p2 = positions + 3 * (v0 + corner[2]);
            double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
            double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
            double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
            for (int c3 = 0; c3 < 3; c3++) {
                double *sum = normals + 3 * (v0 + corner[c3]);
                for (int c = 0; c < 3; c++) sum[c] += n[c];
            }
        }
        v0 += a[SKIN_START].rows, t0 += a[SKIN_TRIS].rows;
    }
    for (Py_ssize_t v = 0; v < nv; v++) {
        double *n = normals + 3 * v;
        double length = sqrt((n[0] * n[0] + n[1] * n[1]) + n[2] * n[2]);
        if (length > 1e-30) {
            for (int c = 0; c < 3; c++) n[c] /= length;
        } else {
            n[0] = 0.0, n[1] = 0.0, n[2] = 1.0;
        }
    }
    out = Py_True;
done:
    PyMem_Free(points);
    if (m) {
        for (Py_ssize_t k = 0; k < nm * SKIN_ARRAYS; k++) {
            if (m[k].taken) PyBuffer_Release(&m[k].view);
        }
    }
    PyMem_Free(m);
    for (int k = 0; k < 7; k++) PyBuffer_Release(&b[k]);
    Py_XINCREF(out);
    return out;
}

/*   md5_joints(position, orientation, parents, quat, rel_t, rel_q, bind) -> True, or None
 *
 * An md5mesh's joints (animkit/io/md5/convert.py's ``mesh_scene``, the reference: ``complete_quat``,
 * ``relative_joints``, ``transforms.compose``) in one pass.  In: position, orientation (x y z): J x 3 float64 in
 * object space; parents: J int64 (-1 for a root, else an earlier joint).  Written: quat, J x 4 float64, the
 * completed rotations; rel_t, J x 3, and rel_q, J x 4 float64, each joint relative to its parent (a root as it is):
 * q_rel = conj(q_p) q, t_rel = conj(q_p) (t - t_p) turned as ``quat_rotate`` turns it; bind, J x 4 x 4 float64, the
 * object-space matrices T R (unit scale).  The operations are the reference's in its order (``quat_mul``'s sums and
 * ``quat_to_matrix3``'s terms left to right), so the values are its own to the bit.  None (nothing written) where
 * the sizes do not fit or a parent is not an earlier joint: the caller's NumPy path then runs. */


static PyObject *md5_joints(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer b[7];
    if (!PyArg_ParseTuple(args, "y*y*y*w*w*w*w*", &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &b[6])) return NULL;
    PyObject *out = Py_None;
    const double *pos = b[0].buf, *orient = b[1].buf;
    const int64_t *parents = b[2].buf;
    double *quat = b[3].buf, *rel_t = b[4].buf, *rel_q = b[5].buf, *bind = b[6].buf;
    Py_ssize_t nj = b[2].len / 8;
    if (b[2].len % 8 || b[0].len / 24 != nj || b[0].len % 24 || b[1].len != b[0].len || b[3].len / 32 != nj ||
        b[3].len % 32 || b[4].len != b[0].len || b[5].len != b[3].len || b[6].len / 128 != nj || b[6].len % 128) {
        goto done;
    }
    for (Py_ssize_t j = 0; j < nj; j++) {
        if (parents[j] < -1 || parents[j] >= j) goto done;
    }
    for (Py_ssize_t j = 0; j < nj; j++) md5_quat(orient[3 * j], orient[3 * j + 1], orient[3 * j + 2], quat + 4 * j);
    for (Py_ssize_t j = 0; j < nj; j++) {
        const double *q = quat + 4 * j, *t = pos + 3 * j;
        double *rq = rel_q + 4 * j, *rt = rel_t + 3 * j;
        if (parents[j] < 0) {
            for (int c = 0; c < 4; c++) rq[c] = q[c];
            for (int c = 0; c < 3; c++) rt[c] = t[c];
        } else {
            const double *p = quat + 4 * parents[j], *tp = pos + 3 * parents[j];
            double a[4] = {p[0] * -1.0, p[1] * -1.0, p[2] * -1.0, p[3]};  /* quat_conjugate */
            rq[0] = ((a[3] * q[0] + a[0] * q[3]) + a[1] * q[2]) - a[2] * q[1];  /* quat_mul(a, q) */
            rq[1] = ((a[3] * q[1] - a[0] * q[2]) + a[1] * q[3]) + a[2] * q[0];
            rq[2] = ((a[3] * q[2] + a[0] * q[1]) - a[1] * q[0]) + a[2] * q[3];
            rq[3] = ((a[3] * q[3] - a[0] * q[0]) - a[1] * q[1]) - a[2] * q[2];
            double d[3] = {t[0] - tp[0], t[1] - tp[1], t[2] - tp[2]};
            md5_turn(a, d, rt);
        }
        double x = q[0], y = q[1], z = q[2], w = q[3];  /* quat_to_matrix3, then the translation */
        double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
        double m[16] = {1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy), t[0],
                        2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx), t[1],
                        2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy), t[2],
                        0.0, 0.0, 0.0, 1.0};
        memcpy(bind + 16 * j, m, sizeof m);
    }
    out = Py_True;
done:
    for (int k = 0; k < 7; k++) PyBuffer_Release(&b[k]);
    Py_INCREF(out);
    return out;
}
