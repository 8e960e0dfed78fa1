/* animkit.io.fbx._fbxbin: the binary FBX record walk of animkit/io/fbx/binary.py in C (optional, compiled).
 *
 *   tree(data, wide, node_cls, root, array, frombuffer, dtypes[, inflate]) -> True   every record read into root's
 *                                                                           children
 *                                                                        -> False  a record breaks a rule
 *
 * The same walk as binary.parse_binary: records EndOffset, NumProperties, PropertyListLen (u32, or
 * u64 when ``wide``), NameLen u8, name, properties, children closed by a null record; the top level
 * ends with a null record or where no record header fits.  Nodes are made as
 * ``node_cls(name, props, children, offset)`` makes them (a type: object.__new__ and the four attributes
 * set as its dataclass __init__ sets them) and appended to their parent's ``children`` list.
 * Scalar and string properties are decoded here (bool for C / B, latin-1 names, UTF-8 strings with
 * replacement, bytes for R; short names and ASCII strings shared through ``cached_str``'s cache); a raw
 * (encoding 0) array of f / d / l / i / c in a bytes object, its header and size checked as binary.py checks them, is ``frombuffer(data, dtypes[code], count, offset)``
 * (``dtypes``: the dtypes of "fdlibc" in that order; no copy, read-only as binary.py's arrays are; one of up to
 * 4096 bytes views a copy of its bytes, as binary.py's do, so that short arrays do not hold the file's bytes), and
 * a zlib (encoding 1) array is inflated here -- by ``inflate(memoryview, size)`` (binary.INFLATE, libdeflate's)
 * where given, else by zlib where it was found at install -- and every other array property (bool, empty, a zlib
 * array neither inflates as binary.py would take it, or ``data`` not bytes) is handed to ``array(code, pos,
 * end)``, the Python reader (its bounds, zlib and inflation-budget checks), which returns (value, next
 * pos) or raises.
 *
 * False is returned at the first broken rule, before anything past it is read: the caller then
 * runs the Python walk, whose FormatError names the place.  The Python code is the reference and
 * the fallback; tests compare the two trees on the corpus and on damaged files.  Plain CPython C
 * API and the buffer protocol; time linear in the input (every step consumes bytes).
 *
 *   text(data, node_cls, root, run, numbers) -> [(node, declared count), ...]   every token read
 *                                            -> None                             anything else
 *
 * The tokenizer of animkit/io/fbx/text.py (``parse_text``, the reference) over the file's UTF-8 bytes:
 * the same tokens (blanks and ``;`` comments skipped, ``key:``, quoted strings, number runs, ``*N``,
 * braces, commas, bare words), the same nodes (``node_cls(name, props, children, line)``, the line of
 * the key) and the same values: strings decoded from UTF-8 with replacement, number runs handed to the
 * Python side as str, first the charset scan to ``run`` (an array, or None: then the number token to
 * ``numbers``, which returns an array or raises ValueError).  The ``*N`` counts of the nodes closed are
 * returned for text.py to check.  None, before anything past it is trusted, at anything the Python
 * tokenizer would refuse or read otherwise: a byte over 0x7f outside a string or comment (the Python
 * classes are Unicode-aware), a token error, a count of over 18 digits, a ValueError; the caller then
 * runs the Python tokenizer on the file, for its tree or its FormatError.  Linear in the input.
 *
 *   properties(node, ndarray, flat) -> {name: values}
 *
 * animkit/io/fbx/tree.py's ``properties`` (the reference): the P records of the node's first
 * ``Properties70`` child (values from the 5th) and then of its first ``Properties60`` (from the 4th), each
 * record's values its props, or ``flat(props)`` where they hold an ``ndarray`` (ASCII number runs), kept
 * where the first is a str.
 *
 *   connections(records, roots, children, parents, ndarray, flat) -> None
 *
 * animkit/io/fbx/document.py's connection walk (``python_connections``, the reference): for each record of
 * ``Connections`` its values (``flat(props)`` where they hold an ndarray), skipped with fewer than 3 or a first
 * value that is not a str, or a ``PP`` link; child and parent (a str in the tuple ``roots``, the 6.x scene root,
 * read as 0), the property (the 4th value where it is a str, kept for ``OP`` links only); then
 * ``children.setdefault(parent, []).append((child, prop))`` and ``parents.setdefault(child, []).append((parent,
 * prop))``.  Exceptions (an unhashable id) propagate as the reference's would.
 *
 *   unique_corners(columns, first, inverse[, in_order]) -> V, -1 or -2
 *
 * animkit/io/collada/geometry.py's ``unique_rows(np.stack(columns, axis=1))`` (the reference) for m int64 columns
 * of n > 0 values (1-D buffers, strided ones too: a column of a 2-D array needs no copy): each row's key is the sum
 * of ``(column - its minimum) x (product of the spans before it)``, exact below 2**62; the V distinct keys in
 * increasing order, ``first[r]`` the first row of the r-th (what np.unique's return_index gives) and ``inverse[i]``
 * the rank of row i's key, written into the writable int64 buffers ``first`` and ``inverse`` (n values each, 8-byte
 * aligned: ValueError else).  -1,
 * nothing written, where the spans' product reaches 2**62 (unique_rows then sorts the rows themselves); with
 * ``in_order`` true, -2, nothing written, where the keys are strictly increasing already (each row its own, in
 * order: first and inverse would both be 0 ... n - 1).  One hashing pass over the rows and a radix sort of the
 * distinct keys: linear in n.
 *
 *   objects(records, templates, obj_cls, roots, ndarray, flat, objects, order) -> the last GlobalSettings record, or None
 *
 * animkit/io/fbx/document.py's object walk (``python_objects`` with ``_object``, the reference): for each record
 * of ``Objects`` but GlobalSettings, its values (as in ``connections``); none, or a first value neither a number
 * (int or float, not bool) nor a str: skipped; a number: id, raw name (2nd, else ""), subtype (3rd, else ""); a
 * str: id and raw name, subtype the 2nd; the name ``split_name``'s (the text before "\x00\x01", else after the
 * first "::", else all of it; a raw name not a str is str() first); the subtype "" where it is not a str; the
 * properties ``properties(record)`` over a copy of ``templates[record name]`` where there is one; an id among
 * ``roots`` read as 0.  ``obj_cls(id, cls, name, kind, node, props)`` made as make_node makes nodes, then
 * ``order.append(id)`` where ``id not in objects`` and ``objects[id] = obj``.
 *
 *   curve_fields(nodes, fields, dtypes, ndarray) -> [[6 arrays or None] for each node], or None
 *
 * The field search of animkit/io/fbx/animation.py's ``_raw_fields`` (the reference) over many AnimationCurve
 * nodes: per node, the first child of each name in ``fields`` (name -> slot 0..5) whose only value is a 1-D
 * ndarray of one of the dtypes ``dtypes[slot]`` (a tuple of dtype objects, compared by identity: the builtin
 * dtypes the binary walk gives).  None, for the reference to decide, where any such child has children, other
 * than one value, or a value that is not such an array.
 *
 *   curve_arrays(nodes, fields, dtypes, ndarray) -> (live, ks, ticks, values, flags, nflags, refs, data, ndata), or None
 *
 * animkit/io/fbx/animation.py's ``_concatenated(_raw_curve_arrays(...))`` (the reference) in one pass: each node's
 * fields found as curve_fields finds them, then every curve with keys (``live``: one byte a node) concatenated:
 * int64 ticks, float64 values, int64 flags (a curve without any: one 4) and refs (where their count is not the
 * flags': the curve's key count each), float64 data, and per such curve its int64 key, flag and data counts, each
 * a bytearray.  None, for the reference to decide, where curve_fields gives None, a curve's key times and values
 * differ in count, or an array is not contiguous native int (up to 4 bytes unsigned) / float32 / float64 data.
 *
 *   bezier(v0, v1, m0, m1, right, left, s, out, steps) -> None
 *
 * animkit/io/fbx/animation.py's ``bezier`` (the reference; its NumPy steps element by element, in the same order
 * of the same IEEE operations: the same bits) over contiguous 1-D float64 arrays of one length, written into the
 * writable ``out``: at most ``steps`` safeguarded Newton steps, all samples stepping until none moves more than
 * 1e-15.  ValueError for other arrays.
 *
 *   mesh_columns(pvi, num_points, layers, material, block[, dedup]) -> (P, T), (P, T, V) with dedup, or None
 *
 * animkit/io/fbx/geometry.py's corner split (``corners_of``, ``fan``, ``_layer_index`` of each layer and
 * ``_material_index``: the references, which read the mesh again for their FormatError where this returns None)
 * over ``pvi`` (int64, n > 0 values; a negative ``~v`` closes a polygon, an unclosed last one is closed),
 * ``layers`` a sequence of (mapping, table, rows) -- mapping 0 corner, 1 control point, 2 polygon, 3 all; table
 * an int64 buffer (IndexToDirect) or None; rows the layer's D value rows -- and ``material`` (mapping, table)
 * (table None: slot 0 everywhere), into the writable int64 ``block`` of (9 + len(layers)) x n values: points,
 * polygon, starts (P), sizes (P), face (T), triangles (3T, corner numbers), one index column per layer (its
 * value row, D for a missing value), the material slot of each corner.  None, nothing trusted, where a control
 * point reaches ``num_points``, an index passes its table or its D rows, a mapping or buffer is out of range, or
 * ``pvi`` or a table is not 8-byte aligned (ValueError for a ``block`` that is not).
 * With ``dedup`` true the block holds (11 + len(layers)) x n values: after the material slots, ``unique_corners`` of
 * the columns points, layers, material (first: V values, then inverse: n), its keys summed over the bounds known
 * here (points below num_points, a layer's rows 0 .. D, slots 0 .. the largest) where unique_corners takes each
 * column's span: the same order of the same rows, so the same first and inverse; V = -1, those two not written,
 * where the bounds' product reaches 2**62 (or n 2**31).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#define MAX_DEPTH_INIT 64

static uint32_t rd_u32(const unsigned char *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static uint64_t rd_u64(const unsigned char *p) { uint64_t v; memcpy(&v, p, 8); return v; }

/* Properties of one record into a new list; NULL with an exception set (from ``array``), or
 * NULL with *broken = 1 and no exception when the property list breaks a rule. */
static PyObject *S_NAME, *S_PROPS, *S_CHILDREN, *S_WHERE, *EMPTY_TUPLE;  /* made at import */

/* Where ``cls`` keeps each of name, props, children, where in a plain writable object slot (a slots dataclass, as
 * FBXNode is: its member descriptors, the generic __setattr__, the type itself of type ``type``), their offsets in
 * at[] and 1; else 0.  Found once per class, again when the class changes (its version tag). */
static PyObject *slots_cls;
static unsigned int slots_tag;
static Py_ssize_t slots_at[4];
static int slots_ok;

static int node_slots(PyObject *cls, Py_ssize_t at[4]) {
    PyTypeObject *t = (PyTypeObject *)cls;
    if (cls == slots_cls && PyType_HasFeature(t, Py_TPFLAGS_VALID_VERSION_TAG) && t->tp_version_tag == slots_tag) {
        memcpy(at, slots_at, sizeof slots_at);
        return slots_ok;
    }
    int ok = Py_IS_TYPE(cls, &PyType_Type) && t->tp_setattro == PyObject_GenericSetAttr;
    PyObject *names[4] = {S_NAME, S_PROPS, S_CHILDREN, S_WHERE};
    for (int i = 0; i < 4 && ok; i++) {
        PyObject *d = _PyType_Lookup(t, names[i]);  /* borrowed: what setting the attribute finds */
        ok = d && Py_IS_TYPE(d, &PyMemberDescr_Type);
        if (!ok) break;
        PyMemberDef *m = ((PyMemberDescrObject *)d)->d_member;
        ok = m->type == T_OBJECT_EX && !(m->flags & READONLY) && m->offset > 0 &&
             PyType_IsSubtype(t, ((PyMemberDescrObject *)d)->d_common.d_type);
        at[i] = m->offset;
    }
    if (!PyType_HasFeature(t, Py_TPFLAGS_VALID_VERSION_TAG)) return ok;  /* no tag to trust: not cached */
    Py_XSETREF(slots_cls, Py_NewRef(cls));
    slots_tag = t->tp_version_tag;
    slots_ok = ok;
    memcpy(slots_at, at, sizeof slots_at);
    return ok;
}

/* ``node.name`` (field 0), ``.props`` (1), ``.children`` (2) or ``.where`` (3), a new reference: read from its slot where
 * the node is an instance of the class ``node_slots`` last found slotted (its version tag unchanged, attribute
 * lookup the generic one: what getattr then reads), else PyObject_GetAttr. */
static PyObject *node_attr(PyObject *node, int field) {
    PyTypeObject *t = Py_TYPE(node);
    if ((PyObject *)t == slots_cls && slots_ok && PyType_HasFeature(t, Py_TPFLAGS_VALID_VERSION_TAG) &&
        t->tp_version_tag == slots_tag && t->tp_getattro == PyObject_GenericGetAttr) {
        PyObject *v = *(PyObject **)((char *)node + slots_at[field]);
        if (v) return Py_NewRef(v);
    }
    PyObject *names[4] = {S_NAME, S_PROPS, S_CHILDREN, S_WHERE};
    return PyObject_GetAttr(node, names[field]);
}

/* A node: ``node_cls(name, props, children, where)`` as its dataclass __init__ makes it (the four attributes
 * set in that order) without running that __init__ in Python: object.__new__ then the attributes, written straight
 * into their slots where ``node_slots`` finds them (what setting them would do: the new object's slots are empty). */
/* The str of the ``n`` bytes at ``s`` as latin-1 (``utf8`` 0: record names) or as UTF-8 with replacement (1: ``S``
 * properties), shared through a small direct-mapped cache of short strings (records repeat their names and P records
 * their type names): the cached str where it holds these bytes (a latin-1 str's 1-byte data are its bytes; UTF-8
 * bytes are looked up only when all ASCII, where both decodings agree), else a new one that takes its place. */
#define STR_CACHE 512
#define STR_CACHED 48  /* bytes: longer strings are decoded each time */
static PyObject *str_cache[STR_CACHE];

static PyObject *cached_str(const unsigned char *s, Py_ssize_t n, int utf8) {
    if (n > STR_CACHED) goto decode;
    uint64_t head = 0, tail = 0, high = 0;  /* the first and the last 8 bytes (fewer: zero-padded) */
    if (n >= 8) {
        head = rd_u64(s);
        tail = rd_u64(s + n - 8);
    } else {
        for (Py_ssize_t i = 0; i < n; i++) head |= (uint64_t)s[i] << (8 * i);
    }
    if (utf8) {  /* any byte over 0x7f */
        Py_ssize_t i = 0;
        for (; i + 8 <= n; i += 8) { uint64_t w; memcpy(&w, s + i, 8); high |= w; }
        for (; i < n; i++) high |= s[i];
        if (high & 0x8080808080808080ULL) goto decode;
    }
    uint64_t h = (head * 0x9E3779B97F4A7C15ULL) ^ (tail * 0xC2B2AE3D27D4EB4FULL) ^ (uint64_t)n;
    PyObject **e = &str_cache[(h >> 40) & (STR_CACHE - 1)];
    if (*e && PyUnicode_GET_LENGTH(*e) == n && PyUnicode_KIND(*e) == PyUnicode_1BYTE_KIND &&
        memcmp(PyUnicode_DATA(*e), s, (size_t)n) == 0)
        return Py_NewRef(*e);
    PyObject *v = PyUnicode_DecodeLatin1((const char *)s, n, NULL);
    if (v) Py_XSETREF(*e, Py_NewRef(v));
    return v;
decode:
    return utf8 ? PyUnicode_DecodeUTF8((const char *)s, n, "replace") : PyUnicode_DecodeLatin1((const char *)s, n, NULL);
}

static PyObject *make_node(PyObject *node_cls, PyObject *name, PyObject *props, PyObject *kids, Py_ssize_t where) {
    if (!PyType_Check(node_cls)) return PyObject_CallFunction(node_cls, "OOOn", name, props, kids, where);
    PyTypeObject *t = (PyTypeObject *)node_cls;
    Py_ssize_t off[4];
    if (node_slots(node_cls, off) && !PyType_HasFeature(t, Py_TPFLAGS_IS_ABSTRACT) && t->tp_new == PyBaseObject_Type.tp_new) {
        /* what object.__new__ does for a class that is not abstract, given no arguments: tp_alloc, its slots NULL */
        PyObject *at = PyLong_FromSsize_t(where);
        PyObject *node = at ? t->tp_alloc(t, 0) : NULL;
        if (!node) { Py_XDECREF(at); return NULL; }
        PyObject *values[4] = {Py_NewRef(name), Py_NewRef(props), Py_NewRef(kids), at};
        for (int i = 0; i < 4; i++) Py_XSETREF(*(PyObject **)((char *)node + off[i]), values[i]);
        return node;
    }
    PyObject *node = PyBaseObject_Type.tp_new(t, EMPTY_TUPLE, NULL);
    if (!node) return NULL;
    PyObject *at = PyLong_FromSsize_t(where);
    if (at && node_slots(node_cls, off)) {
        PyObject *values[4] = {name, props, kids, at};
        for (int i = 0; i < 4; i++) {
            PyObject **slot = (PyObject **)((char *)node + off[i]);
            Py_XSETREF(*slot, Py_NewRef(values[i]));
        }
        Py_DECREF(at);
        return node;
    }
    if (!at || PyObject_SetAttr(node, S_NAME, name) < 0 || PyObject_SetAttr(node, S_PROPS, props) < 0 ||
        PyObject_SetAttr(node, S_CHILDREN, kids) < 0 || PyObject_SetAttr(node, S_WHERE, at) < 0) {
        Py_XDECREF(at);
        Py_DECREF(node);
        return NULL;
    }
    Py_DECREF(at);
    return node;
}

typedef struct {
    PyObject *data, *frombuffer, *dtypes;  /* data NULL: every array to ``array`` */
    PyObject *reader;  /* ``array``'s _Reader, whose ``budget`` zlib arrays inflated here draw on; NULL: none here */
    PyObject *inflate;  /* binary.INFLATE, borrowed; NULL: zlib's inflate only (where built in) */
    long long budget;
} Raw;

static PyObject *zlib_array(const unsigned char *d, Py_ssize_t body, uint32_t stored, uint32_t count, int index,
                            Py_ssize_t end, Raw *raw, Py_ssize_t *next, int *skip);
static int zlib_reader(PyObject *array, Raw *raw);
static int budget_to(Raw *raw);
static int budget_from(Raw *raw);

#define SHORT_RAW 4096  /* bytes: a raw array up to this long is copied out of the file's bytes */

static const char ARRAY_CODES[] = "fdlibc";
static const int ARRAY_SIZES[] = {4, 8, 8, 4, 1, 1};

/* A raw array at d[pos] (its code read) as frombuffer(...): a new reference; NULL with an exception; or
 * NULL with *skip = 1 (no exception) when it is left to ``array`` (zlib, bool, empty) or *broken = 1. */
static PyObject *raw_array(const unsigned char *d, Py_ssize_t pos, Py_ssize_t end, unsigned char code, Raw *raw,
                           Py_ssize_t *next, int *skip, int *broken) {
    const char *at = strchr(ARRAY_CODES, code);
    if (!raw->data || code == 'b' || !at) { *skip = 1; return NULL; }
    if (end - pos < 12) { *broken = 1; return NULL; }
    uint32_t count = rd_u32(d + pos), encoding = rd_u32(d + pos + 4), stored = rd_u32(d + pos + 8);
    int index = (int)(at - ARRAY_CODES);
    if (count == 0 || (encoding != 0 && (encoding != 1 || !raw->reader))) { *skip = 1; return NULL; }
    Py_ssize_t body = pos + 12;
    if (encoding == 1) return zlib_array(d, body, stored, count, index, end, raw, next, skip);
    if ((Py_ssize_t)stored > end - body || (uint64_t)stored != (uint64_t)count * (uint64_t)ARRAY_SIZES[index]) {
        *broken = 1;
        return NULL;
    }
    *next = body + (Py_ssize_t)stored;
    /* a short array views a copy of its bytes, as binary.py's do, so that short arrays do not keep the file's bytes
     * alive (the caller can let go of them before the build); so does one whose values do not start aligned in the
     * file's bytes (binary.py's are: compiled code reads the arrays as their C types); a longer one views the file's
     * bytes in place */
    int copied = (Py_ssize_t)stored <= SHORT_RAW || (uintptr_t)(d + body) % (uintptr_t)ARRAY_SIZES[index] != 0;
    PyObject *copy = copied ? PyBytes_FromStringAndSize((const char *)d + body, stored) : NULL;
    if (copied && !copy) return NULL;
    if (copy) {  /* all of the copy: frombuffer(copy, dtype), its count and offset the defaults */
        PyObject *args[2] = {copy, PyTuple_GET_ITEM(raw->dtypes, index)};
        PyObject *out = PyObject_Vectorcall(raw->frombuffer, args, 2, NULL);
        Py_DECREF(copy);
        return out;
    }
    PyObject *args[4] = {raw->data, PyTuple_GET_ITEM(raw->dtypes, index), PyLong_FromUnsignedLong(count),
                         PyLong_FromSsize_t(body)};
    PyObject *out = args[2] && args[3] ? PyObject_Vectorcall(raw->frombuffer, args, 4, NULL) : NULL;
    Py_XDECREF(args[2]);
    Py_XDECREF(args[3]);
    return out;
}

#define SIZED_PROPS 64

static PyObject *props(const unsigned char *d, Py_ssize_t pos, Py_ssize_t count, Py_ssize_t end,
                       PyObject *array, Raw *raw, int *broken) {
    if (count > end - pos) { *broken = 1; return NULL; }
    /* a few properties (most records): the list made at its length and filled (a list left with NULLs by an error is
     * only released, which skips them); many: appended, so that a count only the bytes bound allocates nothing */
    Py_ssize_t sized = count <= SIZED_PROPS ? count : 0;
    PyObject *out = PyList_New(sized);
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
            v = code == 'S' ? cached_str((const unsigned char *)s, n, 1) : PyBytes_FromStringAndSize(s, n);
            pos += 4 + (Py_ssize_t)n;
            break;
        }
        case 'f': case 'd': case 'l': case 'i': case 'b': case 'c': {
            int skip = 0;
            Py_ssize_t after = 0;
            v = raw_array(d, pos, end, code, raw, &after, &skip, broken);
            if (v) { pos = after; break; }
            if (*broken) { Py_DECREF(out); return NULL; }
            if (!skip) { Py_DECREF(out); return NULL; }  /* frombuffer raised */
            if (raw->reader && budget_to(raw) < 0) { Py_DECREF(out); return NULL; }
            PyObject *got = PyObject_CallFunction(array, "Cnn", (int)code, pos, end);
            if (!got || (raw->reader && budget_from(raw) < 0)) { Py_XDECREF(got); Py_DECREF(out); return NULL; }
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
        if (i < sized) { PyList_SET_ITEM(out, i, v); continue; }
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
    PyObject *node_cls, *root, *array, *frombuffer, *dtypes, *inflate = Py_None;
    if (!PyArg_ParseTuple(args, "y*pOOOOO!|O", &view, &wide, &node_cls, &root, &array, &frombuffer, &PyTuple_Type,
                          &dtypes, &inflate))
        return NULL;
    if (PyTuple_GET_SIZE(dtypes) != 6) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_ValueError, "dtypes: the 6 dtypes of \"fdlibc\"");
        return NULL;
    }
    Raw raw = {view.obj && PyBytes_CheckExact(view.obj) ? view.obj : NULL, frombuffer, dtypes, NULL,
               inflate == Py_None ? NULL : inflate, 0};
    if (zlib_reader(array, &raw) < 0) { PyBuffer_Release(&view); return NULL; }
    const unsigned char *d = (const unsigned char *)view.buf;
    Py_ssize_t n = view.len, head = wide ? 25 : 13, pos = 27;
    int collecting = PyGC_Disable();  /* the nodes made here hold no cycles: no collections while they grow */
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
        PyObject *name = cached_str(d + name_at, name_len, 0);
        if (!name) goto done;
        PyObject *plist;
        if (count || length) {
            plist = props(d, props_at, (Py_ssize_t)count, props_end, array, &raw, &broken);
            if (!plist) { Py_DECREF(name); if (broken) break; goto done; }
        } else {
            plist = PyList_New(0);
            if (!plist) { Py_DECREF(name); goto done; }
        }
        PyObject *kids = PyList_New(0);
        PyObject *node = kids ? make_node(node_cls, name, plist, kids, pos) : NULL;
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
    /* the reader's budget as spent here, after a walk that ends without an exception only: setting an attribute
     * with one pending can lose it (a type-cache miss in _PyType_Lookup clears it), and the caller then has a NULL
     * without an error (SystemError) in place of the reader's FormatError */
    if (result && raw.reader && budget_to(&raw) < 0) Py_CLEAR(result);
    Py_XDECREF(raw.reader);
    PyBuffer_Release(&view);
    if (collecting) PyGC_Enable();
    return result;
}


/* -- ASCII FBX ------------------------------------------------------------------------------------- */

static int is_digit_b(unsigned char c) { return c >= '0' && c <= '9'; }
static int is_word_b(unsigned char c) { return is_digit_b(c) || ((c | 32) >= 'a' && (c | 32) <= 'z') || c == '_'; }

/* End of one _NUM of text.py at p (``[-+]?+(?>D++(?:\.D*+)?+|\.D++)(?:[eE][-+]?+D++)?+``), or -1. */
static Py_ssize_t num_end(const unsigned char *d, Py_ssize_t p, Py_ssize_t n) {
    if (p < n && (d[p] == '+' || d[p] == '-')) p++;
    if (p < n && is_digit_b(d[p])) {
        while (p < n && is_digit_b(d[p])) p++;
        if (p < n && d[p] == '.') { p++; while (p < n && is_digit_b(d[p])) p++; }
    } else if (p + 1 < n && d[p] == '.' && is_digit_b(d[p + 1])) {
        p++;
        while (p < n && is_digit_b(d[p])) p++;
    } else {
        return -1;
    }
    if (p < n && (d[p] == 'e' || d[p] == 'E')) {
        Py_ssize_t q = p + 1;
        if (q < n && (d[q] == '+' || d[q] == '-')) q++;
        if (q < n && is_digit_b(d[q])) { while (q < n && is_digit_b(d[q])) q++; p = q; }
    }
    return p;
}

static int is_blank_b(unsigned char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* End of the ``num`` token at p (numbers joined by commas with blanks around them), or -1. */
static Py_ssize_t run_end(const unsigned char *d, Py_ssize_t p, Py_ssize_t n) {
    Py_ssize_t end = num_end(d, p, n);
    if (end < 0) return -1;
    for (;;) {
        Py_ssize_t q = end;
        while (q < n && is_blank_b(d[q])) q++;
        if (q >= n || d[q] != ',') return end;
        q++;
        while (q < n && is_blank_b(d[q])) q++;
        Py_ssize_t next = num_end(d, q, n);
        if (next < 0) return end;
        end = next;
    }
}

typedef struct { PyObject *node, *children; long long declared; } TFrame;

/* Appends a new reference ``v`` (NULL: an error is set) to ``list``; -1 on error. */
static int append_new(PyObject *list, PyObject *v) {
    if (!v) return -1;
    int rc = PyList_Append(list, v);
    Py_DECREF(v);
    return rc;
}

/* ``cb(d[a:b])`` as str; a new reference, or NULL with an exception. */
static PyObject *call_str(PyObject *cb, const unsigned char *d, Py_ssize_t a, Py_ssize_t b) {
    PyObject *s = PyUnicode_DecodeLatin1((const char *)d + a, b - a, NULL);
    if (!s) return NULL;
    PyObject *out = PyObject_CallOneArg(cb, s);
    Py_DECREF(s);
    return out;
}

static PyObject *text(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer view;
    PyObject *node_cls, *root, *run_cb, *numbers_cb;
    if (!PyArg_ParseTuple(args, "y*OOOO", &view, &node_cls, &root, &run_cb, &numbers_cb)) return NULL;
    int collecting = PyGC_Disable();  /* as in tree: the nodes hold no cycles */
    const unsigned char *d = (const unsigned char *)view.buf;
    Py_ssize_t n = view.len, pos = 0, seen = 0, scanned = 0, line = 1;
    if (n >= 3 && d[0] == 0xEF && d[1] == 0xBB && d[2] == 0xBF) pos = seen = 3;
    PyObject *result = NULL, *checks = PyList_New(0);
    PyObject *cur = NULL, *cur_props = NULL, *cur_kids = NULL;  /* the key being read (owned), or NULL */
    long long cur_declared = -1;
    int broken = 0;
    Py_ssize_t depth = -1, cap = MAX_DEPTH_INIT;
    TFrame *stack = PyMem_Malloc(sizeof(TFrame) * cap);
    PyObject *root_children = PyObject_GetAttrString(root, "children");
    if (!checks || !stack || !root_children || !PyList_Check(root_children)) goto done;
    depth = 0;
    stack[0].node = root;
    Py_INCREF(root);
    stack[0].children = root_children;
    Py_INCREF(root_children);
    stack[0].declared = -1;
#define DROP_CURRENT() do { Py_CLEAR(cur); Py_CLEAR(cur_props); Py_CLEAR(cur_kids); cur_declared = -1; } while (0)
#define BREAK_BROKEN() do { broken = 1; goto finish; } while (0)
    while (pos < n) {
        unsigned char c = d[pos];
        if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == 0) { pos++; continue; }
        if (c == ';') { while (pos < n && d[pos] != '\n') pos++; continue; }
        if (c == ',') { pos++; continue; }
        if (c == '+' || c == '-' || c == '.' || is_digit_b(c)) {
            if (!cur) BREAK_BROKEN();  /* a value outside any key */
            if (pos >= scanned) {  /* text.py's charset scan, read by ``run`` */
                Py_ssize_t q = pos;
                while (q < n && (is_digit_b(d[q]) || d[q] == '-' || d[q] == '+' || d[q] == '.' || d[q] == 'e' ||
                                 d[q] == 'E' || d[q] == ',' || is_blank_b(d[q]))) q++;
                if (q < n && d[q] > 0x7f) BREAK_BROKEN();
                scanned = q;
                while (q > pos && is_blank_b(d[q - 1])) q--;
                PyObject *got = call_str(run_cb, d, pos, q);
                if (!got) goto done;
                if (got != Py_None) {
                    if (PyList_Append(cur_props, got) < 0) { Py_DECREF(got); goto done; }
                    Py_DECREF(got);
                    pos = q;
                    continue;
                }
                Py_DECREF(got);
            }
            Py_ssize_t end = run_end(d, pos, n);
            if (end < 0 || (end < n && d[end] > 0x7f)) BREAK_BROKEN();
            PyObject *got = call_str(numbers_cb, d, pos, end);
            if (!got) {
                if (PyErr_ExceptionMatches(PyExc_ValueError)) { PyErr_Clear(); BREAK_BROKEN(); }
                goto done;
            }
            if (append_new(cur_props, got) < 0) goto done;
            pos = end;
            continue;
        }
        if (c == '"') {
            const unsigned char *q = memchr(d + pos + 1, '"', (size_t)(n - pos - 1));
            if (!q) BREAK_BROKEN();
            Py_ssize_t stop = q - d;
            if (!cur) BREAK_BROKEN();
            if (append_new(cur_props, PyUnicode_DecodeUTF8((const char *)d + pos + 1, stop - pos - 1, "replace")) < 0)
                goto done;
            pos = stop + 1;
            continue;
        }
        if (is_word_b(c) && !is_digit_b(c)) {
            Py_ssize_t q = pos + 1;
            while (q < n && (is_word_b(d[q]) || d[q] == '|' || d[q] == '.' || d[q] == '-')) q++;
            if (q < n && d[q] > 0x7f) BREAK_BROKEN();
            Py_ssize_t colon = q;
            while (colon < n && (d[colon] == ' ' || d[colon] == '\t')) colon++;
            if (colon < n && d[colon] == ':') {  /* a key: a new node */
                for (Py_ssize_t i = seen; i < pos; i++) line += d[i] == '\n';
                seen = pos;
                DROP_CURRENT();
                PyObject *name = PyUnicode_DecodeLatin1((const char *)d + pos, q - pos, NULL);
                cur_props = PyList_New(0);
                cur_kids = PyList_New(0);
                if (!name || !cur_props || !cur_kids) { Py_XDECREF(name); goto done; }
                cur = make_node(node_cls, name, cur_props, cur_kids, line);
                Py_DECREF(name);
                if (!cur || PyList_Append(stack[depth].children, cur) < 0) goto done;
                pos = colon + 1;
                continue;
            }
            q = pos + 1;  /* a bare word */
            while (q < n && is_word_b(d[q])) q++;
            if ((q < n && d[q] > 0x7f) || !cur) BREAK_BROKEN();
            if (append_new(cur_props, PyUnicode_DecodeLatin1((const char *)d + pos, q - pos, NULL)) < 0) goto done;
            pos = q;
            continue;
        }
        if (c == '*') {
            Py_ssize_t q = pos + 1;
            long long count = 0;
            while (q < n && is_digit_b(d[q]) && q - pos <= 18) count = count * 10 + (d[q++] - '0');
            if (q == pos + 1 || (q < n && (is_digit_b(d[q]) || d[q] > 0x7f)) || !cur) BREAK_BROKEN();
            cur_declared = count;
            pos = q;
            continue;
        }
        if (c == '{') {
            if (!cur) BREAK_BROKEN();
            if (depth + 1 >= cap) {
                TFrame *grown = PyMem_Realloc(stack, sizeof(TFrame) * cap * 2);
                if (!grown) { PyErr_NoMemory(); goto done; }
                stack = grown;
                cap *= 2;
            }
            depth++;
            stack[depth].node = cur;  /* the references move to the frame */
            stack[depth].children = cur_kids;
            stack[depth].declared = cur_declared;
            cur = NULL;
            cur_kids = NULL;
            Py_CLEAR(cur_props);
            cur_declared = -1;
            pos++;
            continue;
        }
        if (c == '}') {
            if (depth == 0) BREAK_BROKEN();
            DROP_CURRENT();
            TFrame *top = &stack[depth];
            if (top->declared >= 0) {
                PyObject *pair = Py_BuildValue("(OL)", top->node, top->declared);
                if (append_new(checks, pair) < 0) goto done;
            }
            Py_DECREF(top->node);
            Py_DECREF(top->children);
            depth--;
            pos++;
            continue;
        }
        BREAK_BROKEN();  /* a stray character, or a byte over 0x7f */
    }
    if (depth > 0) broken = 1;  /* a node left open */
finish:
    if (broken) { result = Py_None; Py_INCREF(result); }
    else { result = checks; Py_INCREF(result); }
done:
    DROP_CURRENT();
#undef DROP_CURRENT
#undef BREAK_BROKEN
    if (stack) {
        for (Py_ssize_t i = 0; i <= depth; i++) { Py_DECREF(stack[i].node); Py_DECREF(stack[i].children); }
        PyMem_Free(stack);
    }
    Py_XDECREF(checks);
    Py_XDECREF(root_children);
    PyBuffer_Release(&view);
    if (collecting) PyGC_Enable();
    return result;
}

/* -- Properties70 / Properties60 ------------------------------------------------------------------- */

static PyObject *S_TOLIST, *S_SHAPE_ATTR, *S_NDIM_ATTR;  /* made at import */

/* isinstance(p, cls), where the values of the trees are mostly exact ints, floats, strs, bytes and bools: for those
 * and a class whose type is ``type`` (no __instancecheck__ of a metaclass), PyType_IsSubtype, the answer
 * PyObject_IsInstance gives after looking up ``p.__class__`` (which such instances cannot change) for nothing. */
static int is_instance(PyObject *p, PyObject *cls) {
    PyTypeObject *t = Py_TYPE(p);
    if (PyType_CheckExact(cls) && (t == &PyLong_Type || t == &PyFloat_Type || t == &PyUnicode_Type ||
                                   t == &PyBytes_Type || t == &PyBool_Type))
        return PyType_IsSubtype(t, (PyTypeObject *)cls);
    return PyObject_IsInstance(p, cls);
}

/* ``flat(props)`` of a list holding an array: each 1-D array of at most 64 values by its ``tolist()``. */
static PyObject *flat_list(PyObject *props, PyObject *ndarray) {
    PyObject *out = PyList_New(0);
    for (Py_ssize_t i = 0; out && i < PyList_GET_SIZE(props); i++) {
        PyObject *p = PyList_GET_ITEM(props, i);
        int is_array = is_instance(p, ndarray), short_run = 0;
        if (is_array < 0) { Py_CLEAR(out); break; }
        if (is_array) {
            PyObject *ndim = PyObject_GetAttr(p, S_NDIM_ATTR), *shape = ndim ? PyObject_GetAttr(p, S_SHAPE_ATTR) : NULL;
            if (shape) {
                long dims = PyLong_AsLong(ndim);
                if (dims == 1 && PyTuple_Check(shape) && PyTuple_GET_SIZE(shape) == 1) {
                    long long count = PyLong_AsLongLong(PyTuple_GET_ITEM(shape, 0));
                    short_run = count <= 64;
                }
            }
            Py_XDECREF(ndim);
            Py_XDECREF(shape);
            if (!shape || PyErr_Occurred()) { Py_CLEAR(out); break; }
        }
        if (short_run) {
            PyObject *values = PyObject_CallMethodNoArgs(p, S_TOLIST);
            int rc = values ? PyList_SetSlice(out, PyList_GET_SIZE(out), PyList_GET_SIZE(out), values) : -1;
            Py_XDECREF(values);
            if (rc < 0) Py_CLEAR(out);
        } else if (PyList_Append(out, p) < 0) {
            Py_CLEAR(out);
        }
    }
    return out;
}

/* The values of one P record: its props, or ``flat(props)`` when they hold an array (or are not a list). */
static PyObject *record_values(PyObject *props, PyObject *ndarray, PyObject *flat) {
    int plain = PyList_Check(props);
    for (Py_ssize_t i = 0; plain && i < PyList_GET_SIZE(props); i++) {
        int is_array = is_instance(PyList_GET_ITEM(props, i), ndarray);
        if (is_array < 0) return NULL;
        if (is_array) plain = 0;
    }
    if (plain) { Py_INCREF(props); return props; }
    if (PyList_Check(props) && PyType_Check(ndarray)) return flat_list(props, ndarray);
    return PyObject_CallOneArg(flat, props);
}

static PyObject *properties_of(PyObject *node, PyObject *ndarray, PyObject *flat);

static PyObject *properties(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *node, *ndarray, *flat;
    if (!PyArg_ParseTuple(args, "OOO", &node, &ndarray, &flat)) return NULL;
    return properties_of(node, ndarray, flat);
}

static PyObject *properties_of(PyObject *node, PyObject *ndarray, PyObject *flat) {
    PyObject *out = PyDict_New(), *children = node_attr(node, 2);
    PyObject *blocks[2] = {NULL, NULL};  /* the first Properties70, the first Properties60 */
    static const char *NAMES[2] = {"Properties70", "Properties60"};
    static const Py_ssize_t SKIP[2] = {4, 3};
    if (!out || !children) goto fail;
    PyObject *seq = PySequence_Fast(children, "children is not a sequence");
    if (!seq) goto fail;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(seq); i++) {
        PyObject *c = PySequence_Fast_GET_ITEM(seq, i), *name = node_attr(c, 0);
        if (!name) { Py_DECREF(seq); goto fail; }
        for (int b = 0; b < 2; b++) {
            if (!blocks[b] && PyUnicode_Check(name) && PyUnicode_CompareWithASCIIString(name, NAMES[b]) == 0) {
                blocks[b] = c;
                Py_INCREF(c);
            }
        }
        Py_DECREF(name);
    }
    Py_DECREF(seq);
    for (int b = 0; b < 2; b++) {
        if (!blocks[b]) continue;
        PyObject *kids = node_attr(blocks[b], 2);
        PyObject *records = kids ? PySequence_Fast(kids, "children is not a sequence") : NULL;
        Py_XDECREF(kids);
        if (!records) goto fail;
        for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(records); i++) {
            PyObject *props = node_attr(PySequence_Fast_GET_ITEM(records, i), 1);
            PyObject *vals = props ? record_values(props, ndarray, flat) : NULL;
            Py_XDECREF(props);
            if (!vals) { Py_DECREF(records); goto fail; }
            int list = PyList_CheckExact(vals);  /* (the values of the binary and ASCII trees: their list fast paths) */
            Py_ssize_t n = list ? PyList_GET_SIZE(vals) : PySequence_Size(vals);
            int rc = n < 0 ? -1 : 0;
            if (n > 0) {
                PyObject *key = list ? Py_NewRef(PyList_GET_ITEM(vals, 0)) : PySequence_GetItem(vals, 0);
                if (!key) rc = -1;
                else if (PyUnicode_Check(key)) {
                    PyObject *rest = list ? PyList_GetSlice(vals, SKIP[b], n) : PySequence_GetSlice(vals, SKIP[b], n);
                    rc = rest ? PyDict_SetItem(out, key, rest) : -1;
                    Py_XDECREF(rest);
                }
                Py_XDECREF(key);
            }
            Py_DECREF(vals);
            if (rc < 0) { Py_DECREF(records); goto fail; }
        }
        Py_DECREF(records);
    }
    Py_XDECREF(blocks[0]);
    Py_XDECREF(blocks[1]);
    Py_DECREF(children);
    return out;
fail:
    Py_XDECREF(blocks[0]);
    Py_XDECREF(blocks[1]);
    Py_XDECREF(children);
    Py_XDECREF(out);
    return NULL;
}


/* -- Connections ----------------------------------------------------------------------------------- */

/* ``v``, or 0 where it is a str among ``roots`` (a new reference; NULL with an exception). */
static PyObject *connection_end(PyObject *v, PyObject *roots) {
    if (PyUnicode_Check(v)) {
        int found = PySequence_Contains(roots, v);
        if (found < 0) return NULL;
        if (found) return PyLong_FromLong(0);
    }
    Py_INCREF(v);
    return v;
}

/* ``table.setdefault(key, []).append((a, b))``; -1 with an exception. */
static int link_into(PyObject *table, PyObject *key, PyObject *a, PyObject *b) {
    PyObject *list = PyDict_GetItemWithError(table, key);  /* borrowed */
    if (!list) {
        if (PyErr_Occurred()) return -1;
        list = PyList_New(0);
        if (!list) return -1;
        int rc = PyDict_SetItem(table, key, list);
        Py_DECREF(list);  /* the dict holds it */
        if (rc < 0) return -1;
    }
    PyObject *pair = PyTuple_Pack(2, a, b);
    return append_new(list, pair);
}

static PyObject *connections(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *records, *roots, *children, *parents, *ndarray, *flat;
    if (!PyArg_ParseTuple(args, "OO!O!O!OO", &records, &PyTuple_Type, &roots, &PyDict_Type, &children, &PyDict_Type,
                          &parents, &ndarray, &flat))
        return NULL;
    PyObject *seq = PySequence_Fast(records, "records is not a sequence");
    if (!seq) return NULL;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(seq); i++) {
        PyObject *props = node_attr(PySequence_Fast_GET_ITEM(seq, i), 1);
        PyObject *got = props ? record_values(props, ndarray, flat) : NULL;
        Py_XDECREF(props);
        PyObject *vals = got ? PySequence_Fast(got, "values are not a sequence") : NULL;
        Py_XDECREF(got);
        if (!vals) goto fail;
        Py_ssize_t n = PySequence_Fast_GET_SIZE(vals);
        PyObject **v = PySequence_Fast_ITEMS(vals);
        if (n < 3 || !PyUnicode_Check(v[0]) || PyUnicode_CompareWithASCIIString(v[0], "PP") == 0) {
            Py_DECREF(vals);
            continue;
        }
        PyObject *prop = n > 3 && PyUnicode_Check(v[3]) && PyUnicode_CompareWithASCIIString(v[0], "OP") == 0 ? v[3]
                                                                                                            : Py_None;
        PyObject *child = connection_end(v[1], roots);
        PyObject *parent = child ? connection_end(v[2], roots) : NULL;
        int rc = parent ? link_into(children, parent, child, prop) : -1;
        if (rc == 0) rc = link_into(parents, child, parent, prop);
        Py_XDECREF(child);
        Py_XDECREF(parent);
        Py_DECREF(vals);
        if (rc < 0) goto fail;
    }
    Py_DECREF(seq);
    Py_RETURN_NONE;
fail:
    Py_DECREF(seq);
    return NULL;
}

/* -- Unique corner keys ---------------------------------------------------------------------------- */

static uint64_t mix64(uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    x ^= x >> 33;
    return x;
}

#define KEY_LIMIT ((uint64_t)1 << 62)
#define SMALL_SORT 24  /* distinct keys up to this many: insertion sort */
#define SMALL_RADIX 4096  /* distinct keys below this many: 8-bit radix digits (256 bins), else 11-bit (2048) */

/* The distinct values of keys[0 .. n) (each in [0, 2**62)), in increasing order: first[r] the first i of the r-th,
 * ids[i] the rank of keys[i] (``ids`` may be ``keys`` itself: each key is read before its id is written).  One
 * hashing pass (open addressing, int32 slots) and a sort of the distinct keys: insertion sort for up to SMALL_SORT,
 * else radix, 8 bits a pass below SMALL_RADIX keys and 11 bits from there.  The count;
 * -1 with MemoryError; -2 (nothing written) for n of 2**31 or more. */
static Py_ssize_t rank_keys(int64_t *keys, Py_ssize_t n, int64_t *first, int64_t *ids) {
    if (n <= 0 || n > INT32_MAX) return n <= 0 ? 0 : -2;
    Py_ssize_t size = 16;
    while (size < 2 * n) size *= 2;
    int64_t *dkey = PyMem_Malloc(sizeof(int64_t) * 2 * (size_t)n), *dfirst = dkey ? dkey + n : NULL;
    int32_t *slot = PyMem_Malloc(sizeof(int32_t) * (size_t)size);
    int64_t *order = NULL;
    Py_ssize_t count = 0;
    if (!dkey || !slot) goto fail;
    memset(slot, 0xff, sizeof(int32_t) * (size_t)size);
    uint64_t mask = (uint64_t)size - 1, largest = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        int64_t k = keys[i];
        uint64_t h = mix64((uint64_t)k) & mask;
        while (slot[h] >= 0 && dkey[slot[h]] != k) h = (h + 1) & mask;
        if (slot[h] < 0) {
            slot[h] = (int32_t)count;
            dkey[count] = k;
            dfirst[count] = i;
            if ((uint64_t)k > largest) largest = (uint64_t)k;
            count++;
        }
        ids[i] = slot[h];
    }
    /* the distinct ids in increasing key order: least significant digit first */
    order = PyMem_Malloc(sizeof(int64_t) * 3 * (size_t)count);
    if (!order) goto fail;
    int64_t *tmp = order + count, *rank = order + 2 * count, *sorted = order;
    for (Py_ssize_t r = 0; r < count; r++) sorted[r] = r;
    if (count <= SMALL_SORT) {  /* a few keys: insertion sort (the keys are distinct: the one increasing order) */
        for (Py_ssize_t r = 1; r < count; r++) {
            int64_t id = sorted[r], k = dkey[id];
            Py_ssize_t j = r;
            for (; j > 0 && dkey[sorted[j - 1]] > k; j--) sorted[j] = sorted[j - 1];
            sorted[j] = id;
        }
    }
    /* fewer keys than bins of 11 bits: digits of 8 bits, whose histograms cost less than the keys */
    int bits = count < SMALL_RADIX ? 8 : 11;
    uint64_t digit = ((uint64_t)1 << bits) - 1;
    for (int shift = 0; count > SMALL_SORT && shift < 64 && (largest >> shift) != 0; shift += bits) {
        uint32_t hist[2049];  /* (counts below n < 2**31) */
        memset(hist, 0, sizeof(uint32_t) * (size_t)(digit + 2));
        for (Py_ssize_t r = 0; r < count; r++) hist[(((uint64_t)dkey[sorted[r]] >> shift) & digit) + 1]++;
        for (uint64_t b = 0; b < digit; b++) hist[b + 1] += hist[b];
        for (Py_ssize_t r = 0; r < count; r++) tmp[hist[((uint64_t)dkey[sorted[r]] >> shift) & digit]++] = sorted[r];
        int64_t *swap = sorted;
        sorted = tmp;
        tmp = swap;
    }
    for (Py_ssize_t r = 0; r < count; r++) { rank[sorted[r]] = r; first[r] = dfirst[sorted[r]]; }
    for (Py_ssize_t i = 0; i < n; i++) ids[i] = rank[ids[i]];
    PyMem_Free(order);
    PyMem_Free(dkey);
    PyMem_Free(slot);
    return count;
fail:
    PyMem_Free(dkey);
    PyMem_Free(slot);
    PyErr_NoMemory();
    return -1;
}

static PyObject *unique_corners(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *columns, *first_obj, *inverse_obj;
    int in_order = 0;
    if (!PyArg_ParseTuple(args, "OOO|p", &columns, &first_obj, &inverse_obj, &in_order)) return NULL;
    PyObject *seq = PySequence_Fast(columns, "columns is not a sequence");
    if (!seq) return NULL;
    Py_ssize_t m = PySequence_Fast_GET_SIZE(seq), got = 0, n = -1, distinct = -1;
    Py_buffer *views = m > 0 ? PyMem_Calloc((size_t)m, sizeof(Py_buffer)) : NULL;
    Py_buffer first_view = {0}, inverse_view = {0};
    int have_first = 0, have_inverse = 0;
    int64_t *keys = NULL;
    Py_ssize_t steps[64];  /* each column's stride, in int64 values */
    if (!views) { if (m > 0) PyErr_NoMemory(); else PyErr_SetString(PyExc_ValueError, "no columns"); goto done; }
    if (m > 64) { PyErr_SetString(PyExc_ValueError, "at most 64 columns"); goto done; }
    for (; got < m; got++) {
        if (PyObject_GetBuffer(PySequence_Fast_GET_ITEM(seq, got), &views[got], PyBUF_STRIDES | PyBUF_FORMAT) < 0)
            goto done;
        Py_buffer *v = &views[got];
        if (v->itemsize != 8 || !v->format || (strcmp(v->format, "l") && strcmp(v->format, "q") && strcmp(v->format, "<q") &&
                                               strcmp(v->format, "<l") && strcmp(v->format, "=q") && strcmp(v->format, "=l")) ||
            v->ndim != 1 || v->strides[0] % 8 != 0 || ((uintptr_t)v->buf) % 8 != 0) {
            got++;
            PyErr_SetString(PyExc_ValueError, "columns: 1-D int64 buffers");
            goto done;
        }
        steps[got] = v->strides[0] / 8;
        if (n < 0) n = v->shape[0];
        if (v->shape[0] != n) { got++; PyErr_SetString(PyExc_ValueError, "columns of unequal lengths"); goto done; }
    }
    if (PyObject_GetBuffer(first_obj, &first_view, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) goto done;
    have_first = 1;
    if (PyObject_GetBuffer(inverse_obj, &inverse_view, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) goto done;
    have_inverse = 1;
    if (n <= 0 || first_view.len < n * 8 || inverse_view.len < n * 8 ||
        ((uintptr_t)first_view.buf | (uintptr_t)inverse_view.buf) % 8) {
        PyErr_SetString(PyExc_ValueError, "unique_corners: n > 0 rows and outputs of n int64 values (8-byte aligned)");
        goto done;
    }
    /* the spans and their product, as unique_rows finds them (Python ints: exact) */
    uint64_t product = 1;
    int64_t lows[64], bases[64];
    for (Py_ssize_t j = 0; j < m; j++) {
        const int64_t *c = (const int64_t *)views[j].buf;
        Py_ssize_t step = steps[j];
        int64_t lo = c[0], hi = c[0];
        if (step == 1)  /* (a contiguous column: the loop the compiler vectorizes) */
            for (Py_ssize_t i = 1; i < n; i++) { if (c[i] < lo) lo = c[i]; if (c[i] > hi) hi = c[i]; }
        else
            for (Py_ssize_t i = 1; i < n; i++) { int64_t x = c[i * step]; if (x < lo) lo = x; if (x > hi) hi = x; }
        uint64_t span = (uint64_t)hi - (uint64_t)lo + 1;  /* hi - lo < 2**64; 0 when it wraps */
        lows[j] = lo;
        bases[j] = (int64_t)product;
        if (span == 0 || span >= KEY_LIMIT || product >= (KEY_LIMIT + span - 1) / span) { distinct = -1; goto done; }
        product *= span;  /* < 2**62 */
    }
    if (in_order) {  /* row by row, up to the first key not above the one before (soon, for rows out of order) */
        int64_t before = -1;
        Py_ssize_t i = 0;
        for (; i < n; i++) {
            int64_t k = 0;
            for (Py_ssize_t j = 0; j < m; j++) k += (((const int64_t *)views[j].buf)[i * steps[j]] - lows[j]) * bases[j];
            if (k <= before) break;
            before = k;
        }
        if (i == n) { distinct = -2; goto done; }
    }
    keys = PyMem_Malloc(sizeof(int64_t) * (size_t)n);
    if (!keys) { PyErr_NoMemory(); goto done; }
    for (Py_ssize_t i = 0; i < n; i++) keys[i] = 0;
    for (Py_ssize_t j = 0; j < m; j++) {
        const int64_t *c = (const int64_t *)views[j].buf;
        Py_ssize_t step = steps[j];
        if (step == 1)
            for (Py_ssize_t i = 0; i < n; i++) keys[i] += (c[i] - lows[j]) * bases[j];
        else
            for (Py_ssize_t i = 0; i < n; i++) keys[i] += (c[i * step] - lows[j]) * bases[j];
    }
    distinct = rank_keys(keys, n, (int64_t *)first_view.buf, (int64_t *)inverse_view.buf);
    if (distinct == -2) distinct = -1;  /* (2**31 rows or more: unique_rows) */
done:
    for (Py_ssize_t j = 0; j < got; j++) PyBuffer_Release(&views[j]);
    PyMem_Free(views);
    if (have_first) PyBuffer_Release(&first_view);
    if (have_inverse) PyBuffer_Release(&inverse_view);
    PyMem_Free(keys);
    Py_DECREF(seq);
    if (PyErr_Occurred()) return NULL;
    return PyLong_FromSsize_t(distinct);
}

/* -- Objects --------------------------------------------------------------------------------------- */

static PyObject *S_ID, *S_CLS, *S_KIND, *S_NODE, *S_OBJ_PROPS, *SEP_BINARY, *SEP_ASCII;  /* made at import */

/* split_name(raw)[1]: a new reference, or NULL with an exception. */
static PyObject *object_name(PyObject *raw) {
    PyObject *text = PyUnicode_Check(raw) ? (Py_INCREF(raw), raw) : PyObject_Str(raw);
    if (!text) return NULL;
    Py_ssize_t n = PyUnicode_GET_LENGTH(text), at = PyUnicode_Find(text, SEP_BINARY, 0, n, 1);
    PyObject *out = NULL;
    if (at == -2) goto done;
    if (at >= 0) { out = PyUnicode_Substring(text, 0, at); goto done; }
    at = PyUnicode_Find(text, SEP_ASCII, 0, n, 1);
    if (at == -2) goto done;
    if (at >= 0) out = PyUnicode_Substring(text, at + 2, n);
    else { out = text; Py_INCREF(out); }
done:
    Py_DECREF(text);
    return out;
}

static PyObject *properties_of(PyObject *node, PyObject *ndarray, PyObject *flat);

/* _object(node, templates) set into objects / order; 0, or -1 with an exception. */
static int read_object(PyObject *node, PyObject *name, PyObject *templates, PyObject *obj_cls, PyObject *roots,
                       PyObject *ndarray, PyObject *flat, PyObject *objects, PyObject *order) {
    PyObject *props = node_attr(node, 1);
    PyObject *got = props ? record_values(props, ndarray, flat) : NULL;
    Py_XDECREF(props);
    PyObject *vals = got ? PySequence_Fast(got, "values are not a sequence") : NULL;
    Py_XDECREF(got);
    if (!vals) return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(vals);
    PyObject **v = PySequence_Fast_ITEMS(vals), *empty = PyUnicode_New(0, 0);
    PyObject *oid, *raw, *kind;
    int rc = -1;
    if (!empty) { Py_DECREF(vals); return -1; }
    if (n == 0) { rc = 0; goto out; }
    if ((PyLong_Check(v[0]) || PyFloat_Check(v[0])) && !PyBool_Check(v[0])) {
        oid = v[0];
        raw = n > 1 ? v[1] : empty;
        kind = n > 2 ? v[2] : empty;
    } else if (PyUnicode_Check(v[0])) {
        oid = v[0];
        raw = v[0];
        kind = n > 1 ? v[1] : empty;
    } else {
        rc = 0;
        goto out;
    }
    if (!PyUnicode_Check(kind)) kind = empty;
    PyObject *label = object_name(raw);
    PyObject *own = label ? properties_of(node, ndarray, flat) : NULL;
    PyObject *merged = NULL, *id = NULL, *obj = NULL;
    if (!own) goto fail;
    PyObject *template = PyDict_GetItemWithError(templates, name);  /* borrowed */
    if (template) {
        merged = PyDict_Copy(template);
        if (!merged || PyDict_Update(merged, own) < 0) goto fail;
    } else if (PyErr_Occurred()) {
        goto fail;
    } else {
        merged = own;
        Py_INCREF(merged);
    }
    int root = PyUnicode_Check(oid) ? PySequence_Contains(roots, oid) : 0;
    if (root < 0) goto fail;
    id = root ? PyLong_FromLong(0) : (Py_INCREF(oid), oid);
    if (!id) goto fail;
    if (PyType_Check(obj_cls)) {
        obj = PyBaseObject_Type.tp_new((PyTypeObject *)obj_cls, EMPTY_TUPLE, NULL);
        if (obj && (PyObject_SetAttr(obj, S_ID, id) < 0 || PyObject_SetAttr(obj, S_CLS, name) < 0 ||
                    PyObject_SetAttr(obj, S_NAME, label) < 0 || PyObject_SetAttr(obj, S_KIND, kind) < 0 ||
                    PyObject_SetAttr(obj, S_NODE, node) < 0 || PyObject_SetAttr(obj, S_OBJ_PROPS, merged) < 0))
            Py_CLEAR(obj);
    } else {
        obj = PyObject_CallFunctionObjArgs(obj_cls, id, name, label, kind, node, merged, NULL);
    }
    if (!obj) goto fail;
    int seen = PyDict_Contains(objects, id);
    if (seen < 0 || (!seen && PyList_Append(order, id) < 0) || PyDict_SetItem(objects, id, obj) < 0) goto fail;
    rc = 0;
fail:
    Py_XDECREF(label);
    Py_XDECREF(own);
    Py_XDECREF(merged);
    Py_XDECREF(id);
    Py_XDECREF(obj);
out:
    Py_DECREF(empty);
    Py_DECREF(vals);
    return rc;
}

static PyObject *objects(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *records, *templates, *obj_cls, *roots, *ndarray, *flat, *table, *order;
    if (!PyArg_ParseTuple(args, "OO!OO!OOO!O!", &records, &PyDict_Type, &templates, &obj_cls, &PyTuple_Type, &roots,
                          &ndarray, &flat, &PyDict_Type, &table, &PyList_Type, &order))
        return NULL;
    PyObject *seq = PySequence_Fast(records, "records is not a sequence");
    if (!seq) return NULL;
    PyObject *settings = Py_None;
    Py_INCREF(settings);
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(seq); i++) {
        PyObject *node = PySequence_Fast_GET_ITEM(seq, i), *name = node_attr(node, 0);
        if (!name) goto fail;
        int rc = 0;
        if (PyUnicode_Check(name) && PyUnicode_CompareWithASCIIString(name, "GlobalSettings") == 0) {
            Py_DECREF(settings);
            settings = node;
            Py_INCREF(settings);
        } else {
            rc = read_object(node, name, templates, obj_cls, roots, ndarray, flat, table, order);
        }
        Py_DECREF(name);
        if (rc < 0) goto fail;
    }
    Py_DECREF(seq);
    return settings;
fail:
    Py_DECREF(settings);
    Py_DECREF(seq);
    return NULL;
}

/* -- AnimationCurve fields ------------------------------------------------------------------------- */

static PyObject *S_DTYPE, *S_NDIM;  /* made at import */

/* The 6 fields of one curve node into ``got`` (a list of 6 None); 1 found, 0 undecided, -1 with an exception. */
static int curve_node_fields(PyObject *node, PyObject *fields, PyObject *dtypes, PyObject *ndarray, PyObject *got) {
    PyObject *kids = node_attr(node, 2);
    PyObject *seq = kids ? PySequence_Fast(kids, "children is not a sequence") : NULL;
    Py_XDECREF(kids);
    if (!seq) return -1;
    int rc = 1;
    for (Py_ssize_t i = 0; rc == 1 && i < PySequence_Fast_GET_SIZE(seq); i++) {
        PyObject *c = PySequence_Fast_GET_ITEM(seq, i), *name = node_attr(c, 0);
        if (!name) { rc = -1; break; }
        PyObject *slot_obj = PyDict_GetItemWithError(fields, name);  /* borrowed */
        Py_DECREF(name);
        if (!slot_obj) { if (PyErr_Occurred()) rc = -1; continue; }
        long slot = PyLong_AsLong(slot_obj);
        if (slot < 0 || slot > 5) { if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "field slots are 0..5"); rc = -1; break; }
        if (PyList_GET_ITEM(got, slot) != Py_None) continue;
        PyObject *grand = node_attr(c, 2);
        int nested = grand ? PyObject_IsTrue(grand) : -1;
        Py_XDECREF(grand);
        if (nested != 0) { rc = nested < 0 ? -1 : 0; break; }
        PyObject *props = node_attr(c, 1);
        if (!props) { rc = -1; break; }
        PyObject *a = PyList_Check(props) && PyList_GET_SIZE(props) == 1 ? PyList_GET_ITEM(props, 0) : NULL;
        if (!a || (PyObject *)Py_TYPE(a) != ndarray) { Py_DECREF(props); rc = 0; break; }
        Py_INCREF(a);
        Py_DECREF(props);
        PyObject *dtype = PyObject_GetAttr(a, S_DTYPE), *ndim = dtype ? PyObject_GetAttr(a, S_NDIM) : NULL;
        int fits = 0;
        PyObject *allowed = PyTuple_GET_ITEM(dtypes, slot);
        for (Py_ssize_t k = 0; dtype && PyTuple_Check(allowed) && k < PyTuple_GET_SIZE(allowed); k++)
            fits |= PyTuple_GET_ITEM(allowed, k) == dtype;
        if (ndim) fits = fits && PyLong_Check(ndim) && PyLong_AsLong(ndim) == 1;
        Py_XDECREF(dtype);
        Py_XDECREF(ndim);
        if (!ndim) { Py_DECREF(a); rc = -1; break; }
        if (!fits) { Py_DECREF(a); rc = 0; break; }
        PyList_SetItem(got, slot, a);  /* steals a; drops the None */
    }
    Py_DECREF(seq);
    return rc;
}

/* The arguments (nodes, fields, dtypes, ndarray) of curve_fields and curve_arrays: ``nodes`` as a fast sequence (a new
 * reference; the others borrowed), or NULL with an exception. */
static PyObject *curve_args(PyObject *args, PyObject **fields, PyObject **dtypes, PyObject **ndarray) {
    PyObject *nodes;
    if (!PyArg_ParseTuple(args, "OO!O!O", &nodes, &PyDict_Type, fields, &PyTuple_Type, dtypes, ndarray)) return NULL;
    if (PyTuple_GET_SIZE(*dtypes) != 6) { PyErr_SetString(PyExc_ValueError, "dtypes: 6 tuples"); return NULL; }
    return PySequence_Fast(nodes, "nodes is not a sequence");
}

static PyObject *curve_fields(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *fields, *dtypes, *ndarray;
    PyObject *seq = curve_args(args, &fields, &dtypes, &ndarray);
    if (!seq) return NULL;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    PyObject *out = PyList_New(n);
    if (!out) { Py_DECREF(seq); return NULL; }
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *got = PyList_New(6);
        if (!got) goto fail;
        for (int k = 0; k < 6; k++) { Py_INCREF(Py_None); PyList_SET_ITEM(got, k, Py_None); }
        PyList_SET_ITEM(out, i, got);
        int rc = curve_node_fields(PySequence_Fast_GET_ITEM(seq, i), fields, dtypes, ndarray, got);
        if (rc < 0) goto fail;
        if (rc == 0) { Py_DECREF(out); Py_DECREF(seq); Py_RETURN_NONE; }
    }
    Py_DECREF(seq);
    return out;
fail:
    Py_DECREF(out);
    Py_DECREF(seq);
    return NULL;
}

/* -- AnimationCurve arrays, concatenated ----------------------------------------------------------- */

/* 0 signed integers, 1 unsigned integers (up to 4 bytes), 2 float32 / float64; -1 anything else (native order). */
static int curve_elem_kind(const Py_buffer *v) {
    const char *f = v->format;
    if (!f) return -1;
#if PY_LITTLE_ENDIAN
    if (*f == '<') f++;
#endif
    if (*f == '=' || *f == '@') f++;
    if (!f[0] || f[1]) return -1;
    Py_ssize_t s = v->itemsize;
    switch (f[0]) {
    case 'b': case 'h': case 'i': case 'l': case 'q': return s == 1 || s == 2 || s == 4 || s == 8 ? 0 : -1;
    case 'B': case 'H': case 'I': case 'L': return s == 1 || s == 2 || s == 4 ? 1 : -1;
    case 'f': return s == 4 ? 2 : -1;
    case 'd': return s == 8 ? 2 : -1;
    default: return -1;
    }
}

static int64_t curve_int(const Py_buffer *v, int kind, Py_ssize_t i) {
    const char *p = (const char *)v->buf + i * v->itemsize;
    switch (v->itemsize) {
    case 1: return kind ? (int64_t)*(const uint8_t *)p : (int64_t)*(const int8_t *)p;
    case 2: { uint16_t u; memcpy(&u, p, 2); return kind ? (int64_t)u : (int64_t)(int16_t)u; }
    case 4: { uint32_t u; memcpy(&u, p, 4); return kind ? (int64_t)u : (int64_t)(int32_t)u; }
    default: { int64_t x; memcpy(&x, p, 8); return x; }
    }
}

static double curve_float(const Py_buffer *v, Py_ssize_t i) {
    const char *p = (const char *)v->buf + i * v->itemsize;
    if (v->itemsize == 4) { float x; memcpy(&x, p, 4); return (double)x; }
    double x;
    memcpy(&x, p, 8);
    return x;
}

#define CURVE_OUTS 9  /* live, ks, ticks, values, flags, nflags, refs, data, ndata */

static PyObject *curve_arrays(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *fields, *dtypes, *ndarray;
    PyObject *seq = curve_args(args, &fields, &dtypes, &ndarray);
    if (!seq) return NULL;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq), nlive = 0, tot[5] = {0, 0, 0, 0, 0};
    PyObject *got = NULL, *result = NULL, *outs[CURVE_OUTS] = {NULL};
    Py_buffer *views = PyMem_Calloc(n ? (size_t)n * 5 : 1, sizeof(Py_buffer));  /* ticks, values, flags, refs, data */
    Py_ssize_t *lens = PyMem_Calloc(n ? (size_t)n * 5 : 1, sizeof(Py_ssize_t));  /* their lengths; -1 none */
    int *kinds = PyMem_Calloc(n ? (size_t)n * 5 : 1, sizeof(int));
    if (!views || !lens || !kinds) { PyErr_NoMemory(); goto done; }
    for (Py_ssize_t i = 0; i < n * 5; i++) lens[i] = -1;
    static const int slot_of[5] = {0, 1, 2, 3, 4}, want_float[5] = {0, 1, 0, 0, 1};
    int decided = 1;
    for (Py_ssize_t i = 0; decided && i < n; i++) {
        Py_XDECREF(got);
        got = PyList_New(6);
        if (!got) goto done;
        for (int k = 0; k < 6; k++) { Py_INCREF(Py_None); PyList_SET_ITEM(got, k, Py_None); }
        int rc = curve_node_fields(PySequence_Fast_GET_ITEM(seq, i), fields, dtypes, ndarray, got);
        if (rc < 0) goto done;
        if (rc == 0) { decided = 0; break; }
        for (int f = 0; f < 5; f++) {
            PyObject *a = PyList_GET_ITEM(got, slot_of[f]);
            if (f == 1 && a == Py_None) a = PyList_GET_ITEM(got, 5);  /* KeyValueDouble */
            if (a == Py_None) continue;
            Py_buffer *v = &views[i * 5 + f];
            if (PyObject_GetBuffer(a, v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
                v->obj = NULL;
                if (!PyErr_ExceptionMatches(PyExc_BufferError) && !PyErr_ExceptionMatches(PyExc_ValueError)) goto done;
                PyErr_Clear();
                decided = 0;
                break;
            }
            int kind = curve_elem_kind(v);
            if (kind < 0 || (kind == 2) != want_float[f] || v->ndim != 1) { decided = 0; break; }
            kinds[i * 5 + f] = kind;
            lens[i * 5 + f] = v->shape[0];
        }
        if (!decided) break;
        Py_ssize_t k = lens[i * 5] < 0 ? 0 : lens[i * 5], kv = lens[i * 5 + 1] < 0 ? 0 : lens[i * 5 + 1];
        if (k != kv) { decided = 0; break; }  /* the reference's error */
        if (k == 0) continue;
        Py_ssize_t nf = lens[i * 5 + 2] > 0 ? lens[i * 5 + 2] : 1;
        Py_ssize_t nd = lens[i * 5 + 4] < 0 ? 0 : lens[i * 5 + 4];
        if (tot[0] > PY_SSIZE_T_MAX / 16 - k || tot[2] > PY_SSIZE_T_MAX / 16 - nf || tot[4] > PY_SSIZE_T_MAX / 16 - nd) {
            PyErr_NoMemory();
            goto done;
        }
        tot[0] += k;
        tot[2] += nf;
        tot[4] += nd;
        nlive++;
    }
    if (!decided) { Py_INCREF(Py_None); result = Py_None; goto done; }
    Py_ssize_t sizes[CURVE_OUTS] = {n, nlive * 8, tot[0] * 8, tot[0] * 8, tot[2] * 8, nlive * 8, tot[2] * 8, tot[4] * 8,
                                    nlive * 8};
    for (int o = 0; o < CURVE_OUTS; o++)
        if (!(outs[o] = PyByteArray_FromStringAndSize(NULL, sizes[o]))) goto done;
    char *live = PyByteArray_AS_STRING(outs[0]);
    int64_t *ks = (int64_t *)PyByteArray_AS_STRING(outs[1]), *ticks = (int64_t *)PyByteArray_AS_STRING(outs[2]);
    double *values = (double *)PyByteArray_AS_STRING(outs[3]);
    int64_t *flags = (int64_t *)PyByteArray_AS_STRING(outs[4]), *nflags = (int64_t *)PyByteArray_AS_STRING(outs[5]);
    int64_t *refs = (int64_t *)PyByteArray_AS_STRING(outs[6]);
    double *data = (double *)PyByteArray_AS_STRING(outs[7]);
    int64_t *ndata = (int64_t *)PyByteArray_AS_STRING(outs[8]);
    Py_ssize_t c = 0, at_key = 0, at_flag = 0, at_data = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_buffer *v = &views[i * 5];
        Py_ssize_t *len = &lens[i * 5];
        int *kind = &kinds[i * 5];
        Py_ssize_t k = len[0] < 0 ? 0 : len[0];
        live[i] = k > 0;
        if (k == 0) continue;
        for (Py_ssize_t j = 0; j < k; j++) {
            ticks[at_key + j] = curve_int(&v[0], kind[0], j);
            values[at_key + j] = curve_float(&v[1], j);
        }
        Py_ssize_t nf = len[2] > 0 ? len[2] : 1, nd = len[4] < 0 ? 0 : len[4];
        for (Py_ssize_t j = 0; j < nf; j++) {
            flags[at_flag + j] = len[2] > 0 ? curve_int(&v[2], kind[2], j) : 4;  /* _DEFAULT_FLAGS */
            refs[at_flag + j] = len[3] == nf ? curve_int(&v[3], kind[3], j) : (int64_t)k;
        }
        for (Py_ssize_t j = 0; j < nd; j++) data[at_data + j] = curve_float(&v[4], j);
        ks[c] = k;
        nflags[c] = nf;
        ndata[c] = nd;
        c++;
        at_key += k;
        at_flag += nf;
        at_data += nd;
    }
    result = PyTuple_New(CURVE_OUTS);
    if (!result) goto done;
    for (int o = 0; o < CURVE_OUTS; o++) { PyTuple_SET_ITEM(result, o, outs[o]); outs[o] = NULL; }
done:
    for (int o = 0; o < CURVE_OUTS; o++) Py_XDECREF(outs[o]);
    Py_XDECREF(got);
    if (views)
        for (Py_ssize_t i = 0; i < n * 5; i++)
            if (views[i].obj) PyBuffer_Release(&views[i]);
    PyMem_Free(views);
    PyMem_Free(lens);
    PyMem_Free(kinds);
    Py_DECREF(seq);
    return result;
}

/* -- Weighted FBX tangents: the Bezier segments' parameter search ----------------------------------- */

/* A contiguous 1-D float64 buffer of n values (n < 0: any, set); -1 with ValueError / TypeError else. */
static int f64_view(PyObject *obj, Py_buffer *view, Py_ssize_t *n, int writable) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0)) < 0) {
        view->obj = NULL;
        return -1;
    }
    const char *f = view->format;
    int ok = f && view->itemsize == 8 && view->ndim == 1 && (!strcmp(f, "d") || !strcmp(f, "=d") || !strcmp(f, "@d")
#if PY_LITTLE_ENDIAN
                                                            || !strcmp(f, "<d")
#endif
                                                           );
    Py_ssize_t len = ok ? view->shape[0] : 0;
    if (!ok || (*n >= 0 && len != *n)) {
        PyErr_SetString(PyExc_ValueError, "bezier: 1-D float64 arrays of one length");
        PyBuffer_Release(view);
        view->obj = NULL;
        return -1;
    }
    *n = len;
    return 0;
}

static PyObject *bezier(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *objs[8];
    int steps;
    if (!PyArg_ParseTuple(args, "OOOOOOOOi", &objs[0], &objs[1], &objs[2], &objs[3], &objs[4], &objs[5], &objs[6],
                          &objs[7], &steps))
        return NULL;
    Py_buffer views[8];
    Py_ssize_t n = -1;
    int got = 0;
    for (; got < 8; got++)
        if (f64_view(objs[got], &views[got], &n, got == 7) < 0) break;
    if (got < 8) {
        for (int k = 0; k < got; k++) PyBuffer_Release(&views[k]);
        return NULL;
    }
    const double *v0 = views[0].buf, *v1 = views[1].buf, *m0 = views[2].buf, *m1 = views[3].buf;
    const double *right = views[4].buf, *left = views[5].buf, *s = views[6].buf;
    double *out = views[7].buf;
    double *work = PyMem_Malloc((size_t)(n ? n : 1) * 3 * sizeof(double));
    if (!work) {
        for (int k = 0; k < 8; k++) PyBuffer_Release(&views[k]);
        return PyErr_NoMemory();
    }
    double *u = work, *lo = work + n, *hi = work + 2 * n;
    for (Py_ssize_t i = 0; i < n; i++) { u[i] = s[i]; lo[i] = 0.0; hi[i] = 1.0; }
    /* animation.bezier's NumPy steps, element by element in the same order: every sample steps until none moves
       more than 1e-15 (a NaN move keeps them all going, as NumPy's max propagates it) */
    for (int it = 0; it < steps; it++) {
        double moved = 0.0;
        int nan_moved = 0;
        for (Py_ssize_t i = 0; i < n; i++) {
            double ui = u[i], a = right[i], b = 1.0 - left[i], w = 1.0 - ui;
            double f = 3.0 * w * w * ui * a + 3.0 * w * ui * ui * b + ui * ui * ui - s[i];
            double l = f <= 0 ? ui : lo[i], h = f >= 0 ? ui : hi[i];
            double d = 3.0 * w * w * a + 6.0 * w * ui * (b - a) + 3.0 * ui * ui * (1.0 - b);
            double step = ui - f / (d > 0 ? d : 1.0);
            double nxt = f == 0 ? ui : ((d > 0) & (step > l) & (step < h)) ? step : 0.5 * (l + h);
            double m = fabs(nxt - ui);
            if (m != m) nan_moved = 1;
            else if (m > moved) moved = m;
            lo[i] = l;
            hi[i] = h;
            u[i] = nxt;
        }
        if (!nan_moved && moved <= 1e-15) break;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        double ui = u[i], w = 1.0 - ui;
        out[i] = w * w * w * v0[i] + 3.0 * w * w * ui * (v0[i] + right[i] * m0[i]) +
                 3.0 * w * ui * ui * (v1[i] - left[i] * m1[i]) + ui * ui * ui * v1[i];
    }
    PyMem_Free(work);
    for (int k = 0; k < 8; k++) PyBuffer_Release(&views[k]);
    Py_RETURN_NONE;
}

/* -- Mesh corner columns --------------------------------------------------------------------------- */

static int int64_view(PyObject *obj, Py_buffer *view) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    const char *f = view->format;
    if (view->itemsize != 8 || !f || (strcmp(f, "l") && strcmp(f, "q") && strcmp(f, "<q") && strcmp(f, "<l") &&
                                      strcmp(f, "=q") && strcmp(f, "=l"))) {
        PyBuffer_Release(view);
        PyErr_SetString(PyExc_ValueError, "int64 buffers expected");
        return -1;
    }
    return 0;
}

#define MESH_LAYERS 64

/* base[i] of a mapping: the corner itself, its control point, its polygon, or 0 (all); -1 for a code out of range */
static int64_t mapped(int code, Py_ssize_t i, const int64_t *points, const int64_t *polygon) {
    return code == 0 ? (int64_t)i : code == 1 ? points[i] : code == 2 ? polygon[i] : code == 3 ? 0 : -1;
}

static PyObject *mesh_columns(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *pvi_obj, *layers_obj, *material_obj, *block_obj;
    Py_ssize_t num_points, V = -1;
    int dedup = 0;
    if (!PyArg_ParseTuple(args, "OnOOO|p", &pvi_obj, &num_points, &layers_obj, &material_obj, &block_obj, &dedup))
        return NULL;
    PyObject *seq = PySequence_Fast(layers_obj, "layers is not a sequence");
    if (!seq) return NULL;
    Py_ssize_t L = PySequence_Fast_GET_SIZE(seq);
    Py_buffer pvi = {0}, block = {0}, tables[MESH_LAYERS + 1];
    int have_pvi = 0, have_block = 0, has_table[MESH_LAYERS + 1] = {0}, codes[MESH_LAYERS + 1] = {0};
    Py_ssize_t rows[MESH_LAYERS + 1], P = 0, T = 0;
    PyObject *result = NULL;
    int ok = 0;
    if (L > MESH_LAYERS) { result = Py_None; Py_INCREF(result); goto done; }
    if (int64_view(pvi_obj, &pvi) < 0) goto done;
    have_pvi = 1;
    if (PyObject_GetBuffer(block_obj, &block, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) goto done;
    have_block = 1;
    Py_ssize_t n = pvi.len / 8;
    if (n <= 0 || num_points < 0 || block.len / 8 / (9 + 2 * dedup + L) < n) {
        PyErr_SetString(PyExc_ValueError, "mesh_columns: n > 0 corners and a block of (9 + layers) x n int64 values "
                                          "(11 + layers with dedup)");
        goto done;
    }
    for (Py_ssize_t j = 0; j <= L; j++) {  /* layer j < L, then the material (j == L) */
        PyObject *spec = j < L ? PySequence_Fast_GET_ITEM(seq, j) : material_obj;
        Py_ssize_t want = j < L ? 3 : 2;
        if (!PyTuple_Check(spec) || PyTuple_GET_SIZE(spec) != want) {
            PyErr_SetString(PyExc_TypeError, "mesh_columns: a layer is (mapping, table, rows), the material (mapping, table)");
            goto done;
        }
        long code = PyLong_AsLong(PyTuple_GET_ITEM(spec, 0));
        if (code == -1 && PyErr_Occurred()) goto done;
        codes[j] = code < 0 || code > 3 ? -1 : (int)code;
        rows[j] = -1;
        if (j < L) {
            rows[j] = PyLong_AsSsize_t(PyTuple_GET_ITEM(spec, 2));
            if (rows[j] == -1 && PyErr_Occurred()) goto done;
        }
        PyObject *table = PyTuple_GET_ITEM(spec, 1);
        if (table != Py_None) {
            if (int64_view(table, &tables[j]) < 0) goto done;
            has_table[j] = 1;
        }
    }
    if (codes[L] < 0) { result = Py_None; Py_INCREF(result); goto done; }
    for (Py_ssize_t j = 0; j < L; j++)
        if (codes[j] < 0 || rows[j] < 0) { result = Py_None; Py_INCREF(result); goto done; }
    uintptr_t unaligned = (uintptr_t)pvi.buf;  /* (read as int64 here: None for inputs, ValueError for the block) */
    for (Py_ssize_t j = 0; j <= L; j++)
        if (has_table[j]) unaligned |= (uintptr_t)tables[j].buf;
    if ((uintptr_t)block.buf % 8) {
        PyErr_SetString(PyExc_ValueError, "mesh_columns: the block is not 8-byte aligned");
        goto done;
    }
    if (unaligned % 8) { result = Py_None; Py_INCREF(result); goto done; }
    const int64_t *v = (const int64_t *)pvi.buf;
    int64_t *out = (int64_t *)block.buf;
    int64_t *points = out, *polygon = out + n, *starts = out + 2 * n, *sizes = out + 3 * n, *face = out + 4 * n,
            *tri = out + 5 * n, *columns = out + 8 * n, *material = out + (8 + L) * n;
    /* with dedup, unique_corners of the columns (points, layers, material) with its keys summed here as the columns
     * are written, over the bounds known before -- points below num_points, a layer's rows 0 .. D, slots 0 .. the
     * largest entry of the material table -- in place of the columns' own spans: the same order of the same rows,
     * so the same first and inverse; V = -1 where the bounds' product reaches 2**62 */
    int64_t *first = out + (9 + L) * n, *key = NULL, bases[MESH_LAYERS + 1];
    if (dedup) {
        int64_t top = 0;
        for (Py_ssize_t i = 0; has_table[L] && i < tables[L].len / 8; i++)
            if (((const int64_t *)tables[L].buf)[i] > top) top = ((const int64_t *)tables[L].buf)[i];
        uint64_t product = (uint64_t)num_points;
        int fits = product > 0 && product < KEY_LIMIT;
        for (Py_ssize_t j = 0; j <= L && fits; j++) {
            uint64_t span = j < L ? (uint64_t)rows[j] + 1 : (uint64_t)top + 1;
            bases[j] = (int64_t)product;
            fits = span < KEY_LIMIT && product < (KEY_LIMIT + span - 1) / span;
            product *= fits ? span : 1;
        }
        key = fits ? first + n : NULL;  /* the keys in the inverse column, ranked there in place */
    }
    /* corners: control point and polygon of each; polygon starts and sizes */
    Py_ssize_t start = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        int64_t x = v[i];
        int end = x < 0 || i == n - 1;
        int64_t point = x < 0 ? ~x : x;
        if (point >= (int64_t)num_points) { result = Py_None; Py_INCREF(result); goto done; }
        points[i] = point;
        polygon[i] = (int64_t)P;
        if (key) key[i] = point;
        if (end) {
            starts[P] = (int64_t)start;
            sizes[P] = (int64_t)(i + 1 - start);
            P++;
            start = i + 1;
        }
    }
    /* fans: corner numbers (first, first + k, first + k + 1), k = 1 .. size - 2 */
    for (Py_ssize_t p = 0; p < P; p++) {
        for (int64_t k = 1; k + 1 < sizes[p]; k++) {
            face[T] = (int64_t)p;
            tri[3 * T] = starts[p];
            tri[3 * T + 1] = starts[p] + k;
            tri[3 * T + 2] = starts[p] + k + 1;
            T++;
        }
    }
    /* each layer's value row of each corner */
    for (Py_ssize_t j = 0; j < L; j++) {
        int64_t *col = columns + j * n, D = (int64_t)rows[j], base = key ? bases[j] : 0;
        const int64_t *tab = has_table[j] ? (const int64_t *)tables[j].buf : NULL;
        int64_t tn = has_table[j] ? (int64_t)(tables[j].len / 8) : 0;
        int code = codes[j];
        const int64_t *by = code == 1 ? points : code == 2 ? polygon : NULL;  /* else the corner itself or 0 */
        for (Py_ssize_t i = 0; i < n; i++) {
            int64_t m = by ? by[i] : code == 0 ? (int64_t)i : 0;
            if (tab) {
                if (m >= tn) { result = Py_None; Py_INCREF(result); goto done; }
                m = tab[m];
            }
            if (m >= D) { result = Py_None; Py_INCREF(result); goto done; }
            col[i] = m >= 0 ? m : D;
            if (key) key[i] += col[i] * base;
        }
    }
    /* material slot: its polygon's first corner's entry, negative ones 0 */
    if (!has_table[L]) {
        memset(material, 0, sizeof(int64_t) * (size_t)n);
    } else {
        const int64_t *tab = (const int64_t *)tables[L].buf;
        int64_t tn = (int64_t)(tables[L].len / 8);
        if (tn == 0 || codes[L] == 3) {
            int64_t slot = tn ? (tab[0] > 0 ? tab[0] : 0) : 0;
            for (Py_ssize_t i = 0; i < n; i++) material[i] = slot;
            if (key && slot) for (Py_ssize_t i = 0; i < n; i++) key[i] += slot * bases[L];
        } else {
            for (Py_ssize_t i = 0; i < n; i++)
                if (mapped(codes[L], i, points, polygon) >= tn) { result = Py_None; Py_INCREF(result); goto done; }
            for (Py_ssize_t i = 0; i < n; i++) {
                Py_ssize_t c = (Py_ssize_t)starts[polygon[i]];
                int64_t s = tab[mapped(codes[L], c, points, polygon)];
                material[i] = s > 0 ? s : 0;
                if (key) key[i] += material[i] * bases[L];
            }
        }
    }
    if (key) {
        V = rank_keys(key, n, first, key);
        if (V == -1) goto done;
        if (V == -2) V = -1;
    }
    ok = 1;
done:
    for (Py_ssize_t j = 0; j <= MESH_LAYERS; j++)
        if (has_table[j]) PyBuffer_Release(&tables[j]);
    if (have_pvi) PyBuffer_Release(&pvi);
    if (have_block) PyBuffer_Release(&block);
    Py_DECREF(seq);
    if (ok) return dedup ? Py_BuildValue("nnn", P, T, V) : Py_BuildValue("nn", P, T);
    return result;
}

static PyMethodDef methods[] = {
    {"tree", tree, METH_VARARGS, "Binary FBX records into an FBXNode tree (see the module source)."},
    {"text", text, METH_VARARGS, "ASCII FBX text into an FBXNode tree (see the module source)."},
    {"properties", properties, METH_VARARGS, "tree.properties of a node (see the module source)."},
    {"connections", connections, METH_VARARGS, "document.read_document's connection walk (see the module source)."},
    {"objects", objects, METH_VARARGS, "document.read_document's object walk (see the module source)."},
    {"curve_fields", curve_fields, METH_VARARGS, "animation._raw_fields of many curve nodes (see the module source)."},
    {"bezier", bezier, METH_VARARGS, "animation.bezier of float64 arrays into out (see the module source)."},
    {"curve_arrays", curve_arrays, METH_VARARGS, "animation._concatenated of many curve nodes (see the module source)."},
    {"unique_corners", unique_corners, METH_VARARGS, "collada.geometry.unique_rows of int64 columns (see the module source)."},
    {"mesh_columns", mesh_columns, METH_VARARGS, "geometry.py's corner split of a mesh (see the module source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_fbxbin", "Compiled binary FBX record walk and ASCII FBX tokenizer (optional).",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__fbxbin(void) {
    S_NAME = PyUnicode_InternFromString("name");
    S_PROPS = PyUnicode_InternFromString("props");
    S_CHILDREN = PyUnicode_InternFromString("children");
    S_WHERE = PyUnicode_InternFromString("where");
    EMPTY_TUPLE = PyTuple_New(0);
    S_ID = PyUnicode_InternFromString("id");
    S_CLS = PyUnicode_InternFromString("cls");
    S_KIND = PyUnicode_InternFromString("kind");
    S_NODE = PyUnicode_InternFromString("node");
    S_OBJ_PROPS = S_PROPS;
    SEP_BINARY = PyUnicode_FromStringAndSize("\x00\x01", 2);
    SEP_ASCII = PyUnicode_FromString("::");
    S_TOLIST = PyUnicode_InternFromString("tolist");
    S_SHAPE_ATTR = PyUnicode_InternFromString("shape");
    S_NDIM_ATTR = PyUnicode_InternFromString("ndim");
    if (!S_TOLIST || !S_SHAPE_ATTR || !S_NDIM_ATTR) return NULL;
    S_DTYPE = PyUnicode_InternFromString("dtype");
    S_NDIM = PyUnicode_InternFromString("ndim");
    if (!S_DTYPE || !S_NDIM) return NULL;
    if (!S_ID || !S_CLS || !S_KIND || !S_NODE || !SEP_BINARY || !SEP_ASCII) return NULL;
    if (!S_NAME || !S_PROPS || !S_CHILDREN || !S_WHERE || !EMPTY_TUPLE) return NULL;
    return PyModule_Create(&module);
}


/* -- zlib arrays inflated here --------------------------------------------------------------------- */

#ifdef ANIMKIT_ZLIB
#include <zlib.h>
#endif

static PyObject *S_BUDGET, *S_SELF;  /* made on first use */

/* raw->reader and raw->budget from ``array`` (a bound _Reader.array with an int ``budget``); none (no error)
 * where there is no inflater here (no ``inflate`` given, zlib not built in) or ``array`` is something else: every
 * zlib array then goes to ``array``. */
static int zlib_reader(PyObject *array, Raw *raw) {
#ifndef ANIMKIT_ZLIB
    if (!raw->inflate) return 0;
#endif
    if (!S_BUDGET && !(S_BUDGET = PyUnicode_InternFromString("budget"))) return -1;
    if (!S_SELF && !(S_SELF = PyUnicode_InternFromString("__self__"))) return -1;
    if (!raw->data || !PyMethod_Check(array)) return 0;
    PyObject *reader = PyObject_GetAttr(array, S_SELF);
    if (!reader) { PyErr_Clear(); return 0; }
    PyObject *b = PyObject_GetAttr(reader, S_BUDGET);
    if (!b || !PyLong_CheckExact(b)) { Py_XDECREF(b); PyErr_Clear(); Py_DECREF(reader); return 0; }
    int overflow = 0;
    long long v = PyLong_AsLongLongAndOverflow(b, &overflow);
    Py_DECREF(b);
    if (v == -1 && PyErr_Occurred()) { PyErr_Clear(); Py_DECREF(reader); return 0; }
    if (overflow) { Py_DECREF(reader); return 0; }  /* a budget past 2**63: left to the Python reader */
    raw->reader = reader;
    raw->budget = v;
    return 0;
}

/* The budget spent here written to the reader (before ``array`` runs, and at the end), and read back after. */
static int budget_to(Raw *raw) {
    PyObject *b = PyLong_FromLongLong(raw->budget);
    int rc = b ? PyObject_SetAttr(raw->reader, S_BUDGET, b) : -1;
    Py_XDECREF(b);
    return rc;
}

static int budget_from(Raw *raw) {
    PyObject *b = PyObject_GetAttr(raw->reader, S_BUDGET);
    if (!b) return -1;
    int overflow = 0;
    long long v = PyLong_AsLongLongAndOverflow(b, &overflow);
    Py_DECREF(b);
    if (v == -1 && PyErr_Occurred()) return -1;
    if (overflow) { PyErr_SetString(PyExc_OverflowError, "budget past 2**63"); return -1; }
    raw->budget = v;
    return 0;
}

static PyObject *S_FLAGS, *S_WRITEABLE;  /* made on first use */

/* arr.flags.writeable = False: an ndarray over libdeflate's bytearray read-only, as the tree's other arrays are. */
static int read_only(PyObject *arr) {
    if (!S_FLAGS && !(S_FLAGS = PyUnicode_InternFromString("flags"))) return -1;
    if (!S_WRITEABLE && !(S_WRITEABLE = PyUnicode_InternFromString("writeable"))) return -1;
    PyObject *flags = PyObject_GetAttr(arr, S_FLAGS);
    int rc = flags ? PyObject_SetAttr(flags, S_WRITEABLE, Py_False) : -1;
    Py_XDECREF(flags);
    return rc;
}

/* ``inflate(memoryview of the stream, size)``: a new reference to a bytes-like object of exactly ``size`` bytes,
 * or NULL -- with no exception where it refused the stream (an Exception, cleared: zlib or ``array`` reads it
 * then), with one where something else went wrong (e.g. KeyboardInterrupt, passed on). */
static PyObject *inflate_call(PyObject *inflate, const unsigned char *in, uint32_t stored, uint64_t size) {
    PyObject *args[2] = {PyMemoryView_FromMemory((char *)in, (Py_ssize_t)stored, PyBUF_READ),
                         PyLong_FromUnsignedLongLong(size)};
    PyObject *out = args[0] && args[1] ? PyObject_Vectorcall(inflate, args, 2, NULL) : NULL;
    Py_XDECREF(args[0]);
    Py_XDECREF(args[1]);
    if (out && (PyByteArray_CheckExact(out) || PyBytes_CheckExact(out)) && (uint64_t)PyObject_Length(out) == size)
        return out;
    Py_XDECREF(out);
    if (!out && !PyErr_ExceptionMatches(PyExc_Exception)) return NULL;
    PyErr_Clear();
    return NULL;
}

/* A zlib (encoding 1) array inflated here, by ``inflate`` (see inflate_call) or else straight into the bytes object
 * its ndarray views by zlib (binary.py's _Reader.array inflates it the same two ways, in that order): frombuffer(buf,
 * dtype, count, 0), read-only, the budget drawn on.  *skip = 1 (nothing spent, no exception) wherever _Reader.array
 * might decide otherwise -- a check it makes fails, neither inflater takes the stream: an error, output other than
 * exactly the declared size, input left over before the stream's end -- so that it reads the array again for its
 * value or its FormatError. */
static PyObject *zlib_array(const unsigned char *d, Py_ssize_t body, uint32_t stored, uint32_t count, int index,
                            Py_ssize_t end, Raw *raw, Py_ssize_t *next, int *skip) {
    uint64_t size = (uint64_t)count * (uint64_t)ARRAY_SIZES[index];
    if ((Py_ssize_t)stored > end - body || size > 1100ULL * (uint64_t)stored + 64 || size > (uint64_t)raw->budget ||
        raw->budget < 0 || size > (uint64_t)UINT32_MAX || (uint64_t)stored > (uint64_t)UINT32_MAX) {
        *skip = 1;
        return NULL;
    }
    PyObject *buf = NULL;
    if (raw->inflate) {
        buf = inflate_call(raw->inflate, d + body, stored, size);
        if (!buf && PyErr_Occurred()) return NULL;
    }
#ifdef ANIMKIT_ZLIB
    if (!buf) {
        buf = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)size);
        if (!buf) { PyErr_Clear(); *skip = 1; return NULL; }
        z_stream zs;
        memset(&zs, 0, sizeof zs);
        if (inflateInit(&zs) != Z_OK) { Py_DECREF(buf); *skip = 1; return NULL; }
        zs.next_in = (Bytef *)(d + body);
        zs.avail_in = (uInt)stored;
        zs.next_out = (Bytef *)PyBytes_AS_STRING(buf);
        zs.avail_out = (uInt)size;
        int rc = inflate(&zs, Z_FINISH);  /* all of it in one call: no sliding window kept (nor allocated) */
        int ok = (rc == Z_OK || rc == Z_STREAM_END || rc == Z_BUF_ERROR) && (uint64_t)zs.total_out == size &&
                 (rc == Z_STREAM_END || zs.avail_in == 0);
        inflateEnd(&zs);
        if (!ok) Py_CLEAR(buf);
    }
#endif
    if (!buf) { *skip = 1; return NULL; }
    raw->budget -= (long long)size;
    *next = body + (Py_ssize_t)stored;
    PyObject *args[4] = {buf, PyTuple_GET_ITEM(raw->dtypes, index), PyLong_FromUnsignedLong(count), PyLong_FromLong(0)};
    PyObject *out = args[2] && args[3] ? PyObject_Vectorcall(raw->frombuffer, args, 4, NULL) : NULL;
    int writable = PyByteArray_CheckExact(buf);
    Py_DECREF(buf);
    Py_XDECREF(args[2]);
    Py_XDECREF(args[3]);
    if (out && writable && read_only(out) < 0) Py_CLEAR(out);
    return out;
}
