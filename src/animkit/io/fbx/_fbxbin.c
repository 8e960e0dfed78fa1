/* animkit.io.fbx._fbxbin: the binary FBX record walk of animkit/io/fbx/binary.py in C (optional, compiled).
 *
 *   tree(data, wide, node_cls, root, array) -> True    every record read into root's children
 *                                           -> False   a record breaks a rule of the format
 *
 * The same walk as binary.parse_binary: records EndOffset, NumProperties, PropertyListLen (u32, or
 * u64 when ``wide``), NameLen u8, name, properties, children closed by a null record; the top level
 * ends with a null record or where no record header fits.  Nodes are made by calling
 * ``node_cls(name, props, children, offset)`` and appended to their parent's ``children`` list.
 * Scalar and string properties are decoded here (bool for C / B, latin-1 names, UTF-8 strings with
 * replacement, bytes for R); array properties are handed to ``array(code, pos, end)``, the Python
 * reader (its bounds, zlib and inflation-budget checks), which returns (value, next pos) or raises.
 *
 * False is returned at the first broken rule, before anything past it is read: the caller then
 * runs the Python walk, whose FormatError names the place.  The Python code is the reference and
 * the fallback; tests compare the two trees on the corpus and on damaged files.  Plain CPython C
 * API and the buffer protocol; time linear in the input (every step consumes bytes).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#define MAX_DEPTH_INIT 64

static uint32_t rd_u32(const unsigned char *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static uint64_t rd_u64(const unsigned char *p) { uint64_t v; memcpy(&v, p, 8); return v; }

/* Properties of one record into a new list; NULL with an exception set (from ``array``), or
 * NULL with *broken = 1 and no exception when the property list breaks a rule. */
static PyObject *props(const unsigned char *d, Py_ssize_t pos, Py_ssize_t count, Py_ssize_t end,
                       PyObject *array, int *broken) {
    if (count > end - pos) { *broken = 1; return NULL; }
    PyObject *out = PyList_New(0);
    if (!out) return NULL;
    for (Py_ssize_t i = 0; i < count; i++) {
        if (pos >= end) goto bad;
        unsigned char code = d[pos++];
        PyObject *v = NULL;
        Py_ssize_t left = end - pos;
        switch (code) {
        case 'Y': if (left < 2) goto bad; { int16_t x; memcpy(&x, d + pos, 2); v = PyLong_FromLong(x); } pos += 2; break;
        case 'C':  /* a letter (6.x Key modes) is kept as a 1-character string, as the ASCII reader keeps it */
            if (left < 1) goto bad;
            { unsigned char c = d[pos]; v = ((c | 32) >= 'a' && (c | 32) <= 'z') ? PyUnicode_FromStringAndSize((const char *)&c, 1)
                                                                                : PyBool_FromLong(c != 0); }
            pos += 1; break;
        case 'B': if (left < 1) goto bad; v = PyBool_FromLong(d[pos] != 0); pos += 1; break;
        case 'Z': if (left < 1) goto bad; v = PyLong_FromLong((signed char)d[pos]); pos += 1; break;
        case 'I': if (left < 4) goto bad; { int32_t x; memcpy(&x, d + pos, 4); v = PyLong_FromLong(x); } pos += 4; break;
        case 'F': if (left < 4) goto bad; { float x; memcpy(&x, d + pos, 4); v = PyFloat_FromDouble(x); } pos += 4; break;
        case 'D': if (left < 8) goto bad; { double x; memcpy(&x, d + pos, 8); v = PyFloat_FromDouble(x); } pos += 8; break;
        case 'L': if (left < 8) goto bad; { int64_t x; memcpy(&x, d + pos, 8); v = PyLong_FromLongLong(x); } pos += 8; break;
        case 'S': case 'R': {
            if (left < 4) goto bad;
            uint32_t n = rd_u32(d + pos);
            if ((Py_ssize_t)n > left - 4) goto bad;
            const char *s = (const char *)d + pos + 4;
            v = code == 'S' ? PyUnicode_DecodeUTF8(s, n, "replace") : PyBytes_FromStringAndSize(s, n);
            pos += 4 + (Py_ssize_t)n;
            break;
        }
        case 'f': case 'd': case 'l': case 'i': case 'b': case 'c': {
            PyObject *got = PyObject_CallFunction(array, "Cnn", (int)code, pos, end);
            if (!got) { Py_DECREF(out); return NULL; }
            Py_ssize_t next = -1;
            if (PyTuple_Check(got) && PyTuple_GET_SIZE(got) == 2) {
                next = PyLong_AsSsize_t(PyTuple_GET_ITEM(got, 1));
                v = PyTuple_GET_ITEM(got, 0);
                Py_INCREF(v);
            }
            Py_DECREF(got);
            if (next < 0) { Py_XDECREF(v); Py_DECREF(out); if (!PyErr_Occurred()) *broken = 1; return NULL; }
            pos = next;
            break;
        }
        default: goto bad;
        }
        if (!v) { Py_DECREF(out); return NULL; }
        int rc = PyList_Append(out, v);
        Py_DECREF(v);
        if (rc < 0) { Py_DECREF(out); return NULL; }
    }
    if (pos != end) goto bad;
    return out;
bad:
    Py_DECREF(out);
    *broken = 1;
    return NULL;
}

typedef struct { PyObject *children; Py_ssize_t end; } Frame;

static PyObject *tree(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer view;
    int wide;
    PyObject *node_cls, *root, *array;
    if (!PyArg_ParseTuple(args, "y*pOOO", &view, &wide, &node_cls, &root, &array)) return NULL;
    const unsigned char *d = (const unsigned char *)view.buf;
    Py_ssize_t n = view.len, head = wide ? 25 : 13, pos = 27;
    PyObject *result = NULL;
    int broken = 0;
    Py_ssize_t depth = -1, cap = MAX_DEPTH_INIT;  /* frames 0..depth hold a reference to their list */
    Frame *stack = PyMem_Malloc(sizeof(Frame) * cap);
    PyObject *root_children = PyObject_GetAttrString(root, "children");
    if (!stack || !root_children || !PyList_Check(root_children)) goto done;
    depth = 0;
    stack[0].children = root_children;
    Py_INCREF(root_children);
    stack[0].end = n;
    for (;;) {
        Frame *top = &stack[depth];
        Py_ssize_t end = top->end;
        if (depth > 0 && pos == end) { Py_DECREF(top->children); depth--; continue; }
        if (pos > end - head) {
            if (depth == 0) break;
            broken = 1; break;
        }
        uint64_t stop, count, length;
        if (wide) { stop = rd_u64(d + pos); count = rd_u64(d + pos + 8); length = rd_u64(d + pos + 16); }
        else { stop = rd_u32(d + pos); count = rd_u32(d + pos + 4); length = rd_u32(d + pos + 8); }
        unsigned name_len = d[pos + head - 1];
        if (stop == 0) {
            if (count || length || name_len) { broken = 1; break; }
            pos += head;
            if (depth == 0) break;
            if (pos != end) { broken = 1; break; }
            Py_DECREF(top->children);
            depth--;
            continue;
        }
        Py_ssize_t name_at = pos + head, props_at = name_at + name_len;
        if (length > (uint64_t)n || count > (uint64_t)n || stop > (uint64_t)end ||
            (uint64_t)props_at + length > stop) { broken = 1; break; }
        Py_ssize_t props_end = props_at + (Py_ssize_t)length;
        PyObject *name = PyUnicode_DecodeLatin1((const char *)d + name_at, name_len, NULL);
        if (!name) goto done;
        PyObject *plist;
        if (count || length) {
            plist = props(d, props_at, (Py_ssize_t)count, props_end, array, &broken);
            if (!plist) { Py_DECREF(name); if (broken) break; goto done; }
        } else {
            plist = PyList_New(0);
            if (!plist) { Py_DECREF(name); goto done; }
        }
        PyObject *kids = PyList_New(0);
        PyObject *node = kids ? PyObject_CallFunction(node_cls, "OOOn", name, plist, kids, pos) : NULL;
        Py_DECREF(name);
        Py_DECREF(plist);
        if (!node || PyList_Append(top->children, node) < 0) { Py_XDECREF(node); Py_XDECREF(kids); goto done; }
        Py_DECREF(node);
        pos = props_end;
        if (pos < (Py_ssize_t)stop) {
            if (depth + 1 >= cap) {
                Frame *grown = PyMem_Realloc(stack, sizeof(Frame) * cap * 2);
                if (!grown) { Py_DECREF(kids); PyErr_NoMemory(); goto done; }
                stack = grown;
                cap *= 2;
            }
            depth++;
            stack[depth].children = kids;
            stack[depth].end = (Py_ssize_t)stop;
        } else {
            Py_DECREF(kids);
        }
    }
    result = PyBool_FromLong(!broken);
done:
    if (stack) {
        for (Py_ssize_t i = 0; i <= depth; i++) Py_DECREF(stack[i].children);
        PyMem_Free(stack);
    }
    Py_XDECREF(root_children);
    PyBuffer_Release(&view);
    return result;
}

static PyMethodDef methods[] = {
    {"tree", tree, METH_VARARGS, "Binary FBX records into an FBXNode tree (see the module source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_fbxbin", "Compiled binary FBX record walk (optional).",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__fbxbin(void) { return PyModule_Create(&module); }
