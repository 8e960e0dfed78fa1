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
 * Floats are the correctly rounded value, as Python's float() and NumPy's parsers give it: up to 15
 * significant digits with a decimal exponent within +-22 by one exact multiplication or division
 * (both operands exact doubles, so one rounding), otherwise by PyOS_string_to_double.  Time and
 * memory are linear in the text.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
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

static PyObject *decimals(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *text;
    int comma, integer;
    if (!PyArg_ParseTuple(args, "Opp", &text, &comma, &integer)) return NULL;
    const unsigned char *s;
    Py_ssize_t n;
    if (PyUnicode_Check(text)) {
        s = (const unsigned char *)PyUnicode_AsUTF8AndSize(text, &n);
        if (!s) return NULL;
    } else if (PyBytes_Check(text)) {
        s = (const unsigned char *)PyBytes_AS_STRING(text);
        n = PyBytes_GET_SIZE(text);
    } else {
        PyErr_SetString(PyExc_TypeError, "decimals: text must be str or bytes");
        return NULL;
    }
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

static PyMethodDef methods[] = {
    {"decimals", decimals, METH_VARARGS, "Plain decimal numbers of a text as float64 / int64 bytes, or None."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_numtext", "Compiled plain-decimal number runs (optional).",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__numtext(void) { return PyModule_Create(&module); }
