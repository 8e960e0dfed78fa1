/* animkit._native: ahead-of-time compiled kernels for the runtime's hot paths.
 *
 * Built when the package is installed (setup.py, setuptools Extension marked optional); the
 * NumPy code in animkit.anim is the reference these kernels are tested against and the
 * fallback where no build is available.  No NumPy C API: arrays arrive through the buffer
 * protocol, C-contiguous, with the dtypes the Python side (animkit.anim.kernels) prepares;
 * every buffer's item size and length is checked here again, so a wrong call raises
 * ValueError instead of reading past an array.
 *
 * A "job" binds its arrays once (holding the buffers, so the arrays stay alive) and then
 * runs many times with a few scalars: the per-frame cost of a player is the math plus one
 * method call.  Kinds:
 *   pose  - sample a packed clip (STEP / LINEAR / slerp / CUBICSPLINE tracks), T @ R @ S,
 *           local -> world along the hierarchy, palettes world[joint] @ inverse_bind, for
 *           C characters each at its own time (OpenMP over characters);
 *   skin  - linear blend skinning of positions (+ normals: through the palette itself when
 *           every joint is a rotation times one common uniform scale, else through the
 *           inverse-transpose matrices; renormalised); or dual-quaternion skinning;
 *   morph - base + w0 * target[f0] + w1 * target[f1] (vertex animation: two frames in play);
 *   rigid - one node's world matrix applied to a mesh;
 *   frames - vertex animation from the clip time: the key interval (cached), the weights of the two
 *           frames in play, positions and normals lerped and the normals renormalised in one call.
 * Conventions: column vectors, xyzw quaternions, T @ R @ S, parents before children;
 * matrices float64 (palettes for skinning float32 3x4 rows), vertices float32.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#define MAXB 24
#if defined(__GNUC__) || defined(__clang__)
#define NOINLINE __attribute__((noinline)) /* a loop compiled on its own: its restrict pointers stay private */
#else
#define NOINLINE
#endif
enum { K_POSE = 1, K_SKIN, K_MORPH, K_RIGID, K_FRAMES };
enum { STEP = 0, LINEAR = 1, CUBIC = 2 };
enum { SKIN_LBS = 0, SKIN_DQS = 1 };

typedef struct {
    PyObject_HEAD
    int kind;
    int nb;
    Py_buffer b[MAXB];
    /* pose */
    int64_t nn, nt, nk, nc, nj, max_threads;
    const int64_t *parents, *track_of, *starts, *modes;
    const uint8_t *is_rot;
    const double *ktimes, *rest_t, *rest_r, *rest_s;
    const float *ktimes32, *kv, *kin, *kout; /* kv: each track's keys at voff[track], track_width() floats each */
    const int64_t *voff;
    const double *times;       /* (C,) */
    double *world;             /* (C, N, 4, 4) or NULL */
    float *world34;            /* (C, N, 3, 4) float32 or NULL (the crowd's compact world rows) */
    int32_t *cursor;           /* (C, tracks) owned: per character and track, the key interval found last */
    int ibind_affine;          /* every inverse bind's last row is 0 0 0 1 */
    const int64_t *joints;     /* (J,) */
    const double *ibind;       /* (J, 4, 4) */
    float *pal34;              /* (C, J, 3, 4) or NULL */
    double *pal44;             /* (C, J, 4, 4) or NULL */
    double *scratch;           /* (max_threads, N, 12) owned */
    /* skin / morph / rigid */
    int64_t nv, ninf, npal, ntargets, node;
    int method;
    const float *pos, *nrm, *wts, *pal, *targets;
    const uint16_t *jidx;
    const double *mat;         /* rigid: (N, 4, 4) world of the pose job, row ``node`` used */
    float *opos, *onrm;
    /* frames: kframes (keys,) target per key; ntarg (M, V, 3) normal targets; wout (M,) weights written */
    const int64_t *kframes;
    const float *ntarg;
    double *wout;
    int64_t nw, prev0, prev1;
    int fresh;
    float *nmat;               /* (C, J, 12) owned scratch: normal matrices as 3x4 rows */
    float *dq;                 /* (C, J, 12) owned scratch: dual quaternions and scales */
    int *cmodes;               /* (C,) owned scratch: normal path per character */
} Job;

static PyTypeObject JobType;

/* ------------------------------------------------------------------ buffers */

static char fmt_kind(const Py_buffer *v) {
    const char *f = v->format ? v->format : "B";
    while (*f == '<' || *f == '=' || *f == '@' || *f == '|') f++;
    switch (*f) {
    case 'f': case 'd': return 'f';
    case 'b': case 'h': case 'i': case 'l': case 'q': case 'n': return 'i';
    case 'B': case 'H': case 'I': case 'L': case 'Q': case 'N': case '?': return 'u';
    default: return '?';
    }
}

/* Take a C-contiguous buffer of ``count`` items of ``itemsize`` bytes and kind 'f' / 'i' / 'u'.
 * count < 0: any multiple of the item size (the count is returned in *got).  None gives NULL
 * when ``optional``.  Returns 0 or -1 with ValueError set. */
static int take(Job *j, PyObject *o, const char *name, char kind, Py_ssize_t itemsize, Py_ssize_t count,
                int writable, int optional, void **ptr, Py_ssize_t *got) {
    *ptr = NULL;
    if (o == Py_None) {
        if (optional) { if (got) *got = 0; return 0; }
        PyErr_Format(PyExc_ValueError, "%s: an array is required", name);
        return -1;
    }
    if (j->nb >= MAXB) { PyErr_SetString(PyExc_RuntimeError, "too many buffers"); return -1; }
    Py_buffer *v = &j->b[j->nb];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(o, v, flags) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: needs a C-contiguous%s array", name, writable ? " writable" : "");
        return -1;
    }
    j->nb++;
    char k = fmt_kind(v);
    if (v->itemsize != itemsize || (k != kind && !(kind == 'u' && k == 'i' && itemsize == 1))) {
        PyErr_Format(PyExc_ValueError, "%s: expected items of kind '%c' and %zd bytes, got format '%s'", name, kind,
                     itemsize, v->format ? v->format : "B");
        return -1;
    }
    Py_ssize_t n = v->len / itemsize;
    if (count >= 0 && n != count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items, got %zd", name, count, n);
        return -1;
    }
    if (got) *got = n;
    *ptr = v->buf;
    return 0;
}

static Job *job_new(int kind) {
    Job *j = PyObject_New(Job, &JobType);
    if (!j) return NULL;
    char *start = (char *)j + offsetof(Job, kind);
    memset(start, 0, sizeof(Job) - offsetof(Job, kind));
    j->kind = kind;
    return j;
}

static void job_dealloc(Job *j) {
    for (int i = 0; i < j->nb; i++) PyBuffer_Release(&j->b[i]);
    free(j->scratch);
    free(j->cursor);
    free(j->nmat);
    free(j->dq);
    free(j->cmodes);
    PyObject_Free(j);
}

static int clamp_threads(int64_t t) { return t < 1 ? 1 : (t > 256 ? 256 : (int)t); }

/* ------------------------------------------------------------------ pose */

/* Key interval of t among keys [lo, hi): ``a`` = the first key after t (searchsorted side="right" on the
 * float64 times, as the NumPy path).  The character's cursor (the ``a`` found last, relative to lo) is
 * tried first, then the key after it (playback moves forward: a game frame is shorter than most key
 * intervals); otherwise the search runs on the float32 copy of the times (half the cache footprint) and a
 * step or two on the float64 times makes it exact.  Every path gives the same interval. */
static inline void segment(const double *kt, const float *kt32, int64_t lo, int64_t hi, double t, int32_t *cur,
                           int64_t *i0, int64_t *i1, double *alpha, double *dt) {
    int64_t a = lo + *cur;
    if ((a == lo || kt[a - 1] <= t) && (a == hi || kt[a] > t)) {
        /* the last interval again */
    } else if (a < hi && kt[a] <= t && (a + 1 == hi || kt[a + 1] > t)) {
        a++;
    } else {
        int64_t b = hi;
        const float tf = (float)t;
        a = lo;
        while (a < b) { /* first key > t in float32 */
            int64_t m = (a + b) >> 1;
            if (kt32[m] <= tf) a = m + 1; else b = m;
        }
        while (a < hi && kt[a] <= t) a++;
        while (a > lo && kt[a - 1] > t) a--;
    }
    *cur = (int32_t)(a - lo);
    int64_t k0 = a - 1 < lo ? lo : a - 1;
    int64_t k1 = k0 + 1 > hi - 1 ? hi - 1 : k0 + 1;
    double d = kt[k1] - kt[k0], al = 0.0;
    if (d > 0) {
        al = (t - kt[k0]) / d;
        if (!(al >= 0.0)) al = 0.0; /* also NaN */
        if (al > 1.0) al = 1.0;
    }
    *i0 = k0; *i1 = k1; *alpha = al; *dt = d;
}

/* sin and cos of x in [0, pi/2] (a slerp's angle: acos of |dot| times alpha in [0, 1]) by their Taylor
 * series to x^15 / x^16: error below 1e-11 there, a fraction of libm's sincos (no range reduction). */
static inline void sincos_quadrant(double x, double *s, double *c) {
    const double x2 = x * x;
    *s = x * (1.0 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 + x2 * (-1.0 / 39916800 +
         x2 * (1.0 / 6227020800.0 + x2 * (-1.0 / 1307674368000.0))))))));
    *c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 +
         x2 * (1.0 / 479001600 + x2 * (-1.0 / 87178291200.0 + x2 * (1.0 / 20922789888000.0))))))));
}

/* Floats per key of a track in kv (kernels.pack_clip): 3 for a translation or scale, 4 for a rotation,
 * 8 for a slerped rotation (its segment's constants after the value): nothing padded, so a crowd's
 * keys take the least cache. */
static inline int64_t track_width(int64_t mode, int is_rot) { return is_rot ? (mode == LINEAR ? 8 : 4) : 3; }

#if defined(__GNUC__) || defined(__clang__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

static ALWAYS_INLINE void sample_track(const Job *J, int64_t tr, double t, int32_t *cursor, double o[4]) {
    int64_t i0, i1;
    double a, dt;
    const int64_t lo = J->starts[tr], mode = J->modes[tr];
    segment(J->ktimes, J->ktimes32, lo, J->starts[tr + 1], t, cursor + tr, &i0, &i1, &a, &dt);
    const int rot = J->is_rot[tr], nc = rot ? 4 : 3;
    const int64_t width = track_width(mode, rot);
    const float *v0 = J->kv + J->voff[tr] + width * (i0 - lo), *v1 = J->kv + J->voff[tr] + width * (i1 - lo);
    if (mode == STEP) {
        for (int c = 0; c < nc; c++) o[c] = v0[c];
        return;
    }
    if (mode == LINEAR && rot) { /* slerp with the segment's constants (kernels.slerp_segments) */
        const float *s = v0 + 4;
        double a0, a1;
        if (s[1] == 0.0) { a0 = 1.0 - a; a1 = a; }
        else {
            double sa, ca;
            sincos_quadrant(a * s[0], &sa, &ca);
            a0 = ca - s[2] * sa * s[1];
            a1 = sa * s[1];
        }
        a1 *= s[3];
        double x = a0 * v0[0] + a1 * v1[0], y = a0 * v0[1] + a1 * v1[1];
        double z = a0 * v0[2] + a1 * v1[2], w = a0 * v0[3] + a1 * v1[3];
        double n = sqrt(x * x + y * y + z * z + w * w);
        n = n > 0 ? 1.0 / n : 0.0;
        o[0] = x * n; o[1] = y * n; o[2] = z * n; o[3] = w * n;
        return;
    }
    if (mode == LINEAR) {
        double b = 1.0 - a;
        for (int c = 0; c < 3; c++) o[c] = v0[c] * b + v1[c] * a;
        return;
    }
    double s2 = a * a, s3 = s2 * a;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = (s3 - 2 * s2 + a) * dt, h01 = -2 * s3 + 3 * s2, h11 = (s3 - s2) * dt;
    const float *b0 = J->kout + 4 * i0, *a1 = J->kin + 4 * i1;
    for (int c = 0; c < nc; c++) o[c] = h00 * v0[c] + h10 * b0[c] + h01 * v1[c] + h11 * a1[c];
    if (rot) {
        double n = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3]);
        n = n > 0 ? 1.0 / n : 0.0;
        for (int c = 0; c < 4; c++) o[c] *= n;
    }
}

/* o = P @ L for 3x4 affine rows (the implied last row 0 0 0 1): two columns per vector where the compiler
 * has vectors (the same products and sums in the same order as the scalar form, so the same bits). */
static ALWAYS_INLINE void compose34(const double *P, const double *L, double *o) {
#if defined(__GNUC__) || defined(__clang__)
    typedef double v2d __attribute__((vector_size(16)));
    v2d l[6];
    memcpy(l, L, sizeof l);
    for (int r = 0; r < 3; r++) {
        const v2d a0 = {P[4 * r], P[4 * r]}, a1 = {P[4 * r + 1], P[4 * r + 1]}, a2 = {P[4 * r + 2], P[4 * r + 2]};
        const v2d lo = a0 * l[0] + a1 * l[2] + a2 * l[4];
        const v2d hi = a0 * l[1] + a1 * l[3] + a2 * l[5] + (v2d){0.0, P[4 * r + 3]};
        memcpy(o + 4 * r, &lo, sizeof lo);
        memcpy(o + 4 * r + 2, &hi, sizeof hi);
    }
#else
    for (int r = 0; r < 3; r++) {
        const double a0 = P[4 * r], a1 = P[4 * r + 1], a2 = P[4 * r + 2], a3 = P[4 * r + 3];
        o[4 * r + 0] = a0 * L[0] + a1 * L[4] + a2 * L[8];
        o[4 * r + 1] = a0 * L[1] + a1 * L[5] + a2 * L[9];
        o[4 * r + 2] = a0 * L[2] + a1 * L[6] + a2 * L[10];
        o[4 * r + 3] = a0 * L[3] + a1 * L[7] + a2 * L[11] + a3;
    }
#endif
}

/* World rows of one character at clip time t into w: node i's 3x4 rows at w + stride * i (12: packed
 * scratch; 16: straight into a (N, 4, 4) output, whose last rows the caller sets). */
static void pose_one(const Job *J, double t, int32_t *cursor, double *w, const int64_t stride) {
    for (int64_t i = 0; i < J->nn; i++) {
        double tv[4] = {J->rest_t[3 * i], J->rest_t[3 * i + 1], J->rest_t[3 * i + 2], 0};
        double q[4] = {J->rest_r[4 * i], J->rest_r[4 * i + 1], J->rest_r[4 * i + 2], J->rest_r[4 * i + 3]};
        double s[4] = {J->rest_s[3 * i], J->rest_s[3 * i + 1], J->rest_s[3 * i + 2], 0};
        const int64_t *to = J->track_of + 3 * i;
        if (to[0] >= 0) sample_track(J, to[0], t, cursor, tv);
        if (to[1] >= 0) sample_track(J, to[1], t, cursor, q);
        if (to[2] >= 0) sample_track(J, to[2], t, cursor, s);
        double x = q[0], y = q[1], z = q[2], ww = q[3];
        double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z;
        double wx = ww * x, wy = ww * y, wz = ww * z;
        double m[12] = {(1 - 2 * (yy + zz)) * s[0], 2 * (xy - wz) * s[1], 2 * (xz + wy) * s[2], tv[0],
                        2 * (xy + wz) * s[0], (1 - 2 * (xx + zz)) * s[1], 2 * (yz - wx) * s[2], tv[1],
                        2 * (xz - wy) * s[0], 2 * (yz + wx) * s[1], (1 - 2 * (xx + yy)) * s[2], tv[2]};
        double *o = w + stride * i;
        int64_t p = J->parents[i];
        if (p < 0) { memcpy(o, m, sizeof m); continue; }
        compose34(w + stride * p, m, o);
    }
}

/* Pose character ch at time t: world rows into the world output (or scratch), then its palettes. */
static void pose_character(const Job *J, int64_t ch, double t, double *scratch) {
    const double *w = scratch;
    int64_t stride = 12;
    int32_t *cursor = J->cursor + ch * J->nt;
    if (J->world) {
        double *o = J->world + ch * J->nn * 16;
        pose_one(J, t, cursor, o, 16);
        for (int64_t i = 0; i < J->nn; i++) {
            o[16 * i + 12] = 0.0; o[16 * i + 13] = 0.0; o[16 * i + 14] = 0.0; o[16 * i + 15] = 1.0;
        }
        w = o;
        stride = 16;
    } else {
        pose_one(J, t, cursor, scratch, 12);
    }
    if (J->world34) {
        float *o = J->world34 + ch * J->nn * 12;
        if (stride == 12) for (int64_t k = 0; k < 12 * J->nn; k++) o[k] = (float)w[k]; /* one vector loop */
        else for (int64_t i = 0; i < J->nn; i++)
            for (int c = 0; c < 12; c++) o[12 * i + c] = (float)w[stride * i + c];
    }
    if (!J->pal34 && !J->pal44) return;
    for (int64_t j = 0; j < J->nj; j++) {
        const double *W = w + stride * J->joints[j], *B = J->ibind + 16 * j;
        double r[16];
        if (J->ibind_affine) compose34(W, B, r); /* the last row 0 0 0 1: its products are zeros and ones */
        else
            for (int rr = 0; rr < 3; rr++)
                for (int c = 0; c < 4; c++)
                    r[4 * rr + c] = W[4 * rr] * B[c] + W[4 * rr + 1] * B[4 + c] + W[4 * rr + 2] * B[8 + c] + W[4 * rr + 3] * B[12 + c];
        for (int c = 0; c < 4; c++) r[12 + c] = B[12 + c];
        if (J->pal34) {
            float *o = J->pal34 + (ch * J->nj + j) * 12;
            for (int c = 0; c < 12; c++) o[c] = (float)r[c];
        }
        if (J->pal44) memcpy(J->pal44 + (ch * J->nj + j) * 16, r, sizeof r);
    }
}

static void run_pose(const Job *J, const double *times, int64_t nc, int threads) {
    if (threads <= 1 || nc < 2) {
        for (int64_t c = 0; c < nc; c++) pose_character(J, c, times[c], J->scratch);
        return;
    }
    /* dynamic blocks of 16 characters: on a shared machine a thread whose core is taken by another process
     * leaves its remaining blocks to the others instead of holding the whole call up (static halves) */
#pragma omp parallel for num_threads(threads) schedule(dynamic, 16)
    for (int64_t c = 0; c < nc; c++) {
        int tid = 0;
#ifdef _OPENMP
        tid = omp_get_thread_num();
#endif
        pose_character(J, c, times[c], J->scratch + (int64_t)tid * J->nn * 12);
    }
}

/* pose_job(parents, track_of, starts, modes, is_rot, ktimes, ktimes32, kv, voff, kin, kout, rest_t, rest_r,
 *          rest_s, times, world, joints, ibind, pal34, pal44, world34, max_threads) */
static PyObject *pose_job(PyObject *self, PyObject *args) {
    PyObject *o[21], *ov;
    long long max_threads;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOOOOOOOOOOOOL", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7],
                          &ov, &o[8], &o[9], &o[10], &o[11], &o[12], &o[13], &o[14], &o[15], &o[16], &o[17], &o[18],
                          &o[19], &max_threads))
        return NULL;
    Job *J = job_new(K_POSE);
    if (!J) return NULL;
    Py_ssize_t nn, nt1, nk, nc, nj, nkv;
    void *p;
    if (take(J, o[0], "parents", 'i', 8, -1, 0, 0, &p, &nn) < 0) goto fail;
    J->parents = p; J->nn = nn;
    if (take(J, o[1], "track_of", 'i', 8, 3 * nn, 0, 0, &p, NULL) < 0) goto fail;
    J->track_of = p;
    if (take(J, o[2], "starts", 'i', 8, -1, 0, 0, &p, &nt1) < 0) goto fail;
    J->starts = p;
    if (nt1 < 1) { PyErr_SetString(PyExc_ValueError, "starts: needs tracks + 1 items"); goto fail; }
    J->nt = nt1 - 1;
    if (take(J, o[3], "modes", 'i', 8, J->nt, 0, 0, &p, NULL) < 0) goto fail;
    J->modes = p;
    if (take(J, o[4], "is_rot", 'u', 1, J->nt, 0, 0, &p, NULL) < 0) goto fail;
    J->is_rot = p;
    if (take(J, o[5], "ktimes", 'f', 8, -1, 0, 0, &p, &nk) < 0) goto fail;
    J->ktimes = p; J->nk = nk;
    if (take(J, o[6], "ktimes32", 'f', 4, nk, 0, 0, &p, NULL) < 0) goto fail;
    J->ktimes32 = p;
    if (take(J, o[7], "kv", 'f', 4, -1, 0, 0, &p, &nkv) < 0) goto fail;
    J->kv = p;
    if (take(J, ov, "voff", 'i', 8, J->nt, 0, 0, &p, NULL) < 0) goto fail;
    J->voff = p;
    if (take(J, o[8], "kin", 'f', 4, 4 * nk, 0, 0, &p, NULL) < 0) goto fail;
    J->kin = p;
    if (take(J, o[9], "kout", 'f', 4, 4 * nk, 0, 0, &p, NULL) < 0) goto fail;
    J->kout = p;
    if (take(J, o[10], "rest_t", 'f', 8, 3 * nn, 0, 0, &p, NULL) < 0) goto fail;
    J->rest_t = p;
    if (take(J, o[11], "rest_r", 'f', 8, 4 * nn, 0, 0, &p, NULL) < 0) goto fail;
    J->rest_r = p;
    if (take(J, o[12], "rest_s", 'f', 8, 3 * nn, 0, 0, &p, NULL) < 0) goto fail;
    J->rest_s = p;
    if (take(J, o[13], "times", 'f', 8, -1, 0, 0, &p, &nc) < 0) goto fail;
    J->times = p; J->nc = nc;
    if (take(J, o[14], "world", 'f', 8, nc * nn * 16, 1, 1, &p, NULL) < 0) goto fail;
    J->world = p;
    if (take(J, o[15], "joints", 'i', 8, -1, 0, 1, &p, &nj) < 0) goto fail;
    J->joints = p; J->nj = nj;
    if (take(J, o[16], "ibind", 'f', 8, nj * 16, 0, nj == 0, &p, NULL) < 0) goto fail;
    J->ibind = p;
    if (take(J, o[17], "pal34", 'f', 4, nc * nj * 12, 1, 1, &p, NULL) < 0) goto fail;
    J->pal34 = p;
    if (take(J, o[18], "pal44", 'f', 8, nc * nj * 16, 1, 1, &p, NULL) < 0) goto fail;
    J->pal44 = p;
    if (take(J, o[19], "world34", 'f', 4, nc * nn * 12, 1, 1, &p, NULL) < 0) goto fail;
    J->world34 = p;
    /* every index checked once, so the kernels never read outside an array */
    for (int64_t i = 0; i < nn; i++) {
        if (J->parents[i] >= i || J->parents[i] < -1) {
            PyErr_Format(PyExc_ValueError, "parents: node %lld must come after its parent", (long long)i);
            goto fail;
        }
        for (int c = 0; c < 3; c++)
            if (J->track_of[3 * i + c] < -1 || J->track_of[3 * i + c] >= J->nt) {
                PyErr_Format(PyExc_ValueError, "track_of: node %lld names a track outside [0, %lld)", (long long)i,
                             (long long)J->nt);
                goto fail;
            }
    }
    for (int64_t k = 0; k < J->nt; k++)
        if (J->starts[k] < 0 || J->starts[k + 1] <= J->starts[k] || J->starts[k + 1] > nk || J->modes[k] < 0 || J->modes[k] > 2) {
            PyErr_Format(PyExc_ValueError, "track %lld: empty, out of the key arrays or of unknown mode", (long long)k);
            goto fail;
        } else if (J->voff[k] < 0 ||
                   J->voff[k] + track_width(J->modes[k], J->is_rot[k]) * (J->starts[k + 1] - J->starts[k]) > nkv) {
            PyErr_Format(PyExc_ValueError, "voff: track %lld's values lie outside kv", (long long)k);
            goto fail;
        }
    for (int64_t k = 0; k < nj; k++)
        if (J->joints[k] < 0 || J->joints[k] >= nn) {
            PyErr_Format(PyExc_ValueError, "palettes: skin joints must index the %lld nodes", (long long)nn);
            goto fail;
        }
    J->ibind_affine = 1;
    for (int64_t k = 0; k < nj; k++) {
        const double *B = J->ibind + 16 * k;
        if (B[12] != 0.0 || B[13] != 0.0 || B[14] != 0.0 || B[15] != 1.0) J->ibind_affine = 0;
    }
    J->max_threads = clamp_threads(max_threads);
    J->scratch = malloc(sizeof(double) * 12 * (size_t)(nn > 0 ? nn : 1) * (size_t)J->max_threads);
    J->cursor = calloc((size_t)(nc > 0 ? nc : 1) * (size_t)(J->nt > 0 ? J->nt : 1), sizeof(int32_t));
    if (!J->scratch || !J->cursor) { PyErr_NoMemory(); goto fail; }
    return (PyObject *)J;
fail:
    Py_DECREF(J);
    return NULL;
}

/* ------------------------------------------------------------------ skinning */

/* 1 when every (3, 3) part of the (J, 3, 4) palette is a rotation times one common uniform scale. */
static int palette_rigid(const float *pal, int64_t nj) {
    double s2 = -1.0;
    for (int64_t j = 0; j < nj; j++) {
        const float *m = pal + 12 * j;
        double c[3][3];
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 3; k++) c[k][r] = m[4 * r + k];
        double n0 = c[0][0] * c[0][0] + c[0][1] * c[0][1] + c[0][2] * c[0][2];
        double n1 = c[1][0] * c[1][0] + c[1][1] * c[1][1] + c[1][2] * c[1][2];
        double n2 = c[2][0] * c[2][0] + c[2][1] * c[2][1] + c[2][2] * c[2][2];
        double d01 = c[0][0] * c[1][0] + c[0][1] * c[1][1] + c[0][2] * c[1][2];
        double d02 = c[0][0] * c[2][0] + c[0][1] * c[2][1] + c[0][2] * c[2][2];
        double d12 = c[1][0] * c[2][0] + c[1][1] * c[2][1] + c[1][2] * c[2][2];
        if (s2 < 0) s2 = n0;
        double tol = 1e-5 * s2;
        if (!(s2 > 0) || fabs(n0 - s2) > tol || fabs(n1 - s2) > tol || fabs(n2 - s2) > tol || fabs(d01) > tol ||
            fabs(d02) > tol || fabs(d12) > tol)
            return 0;
    }
    return 1;
}

/* Inverse transpose of each palette (3, 3) part as (J, 3, 4) rows (4th column 0), from cofactors
 * (a singular matrix gives its cofactors). */
static void normal_matrices(const float *pal, int64_t nj, float *out) {
    for (int64_t j = 0; j < nj; j++) {
        const float *p = pal + 12 * j;
        double m[3][3], cof[3][3];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) m[r][c] = p[4 * r + c];
        for (int i = 0; i < 3; i++) {
            int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
            for (int k = 0; k < 3; k++) {
                int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
                cof[i][k] = m[i1][k1] * m[i2][k2] - m[i1][k2] * m[i2][k1];
            }
        }
        double det = m[0][0] * cof[0][0] + m[0][1] * cof[0][1] + m[0][2] * cof[0][2];
        double inv = fabs(det) > 1e-300 ? 1.0 / det : 1.0;
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 4; c++) out[12 * j + 4 * r + c] = c < 3 ? (float)(cof[r][c] * inv) : 0.0f;
    }
}

/* One row made unit length, with the same arithmetic as the four-row inv_length (so results do not
 * depend on where a threaded loop splits its rows). */
static inline void renorm3(float *n) {
    float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    if (!(l2 > 0)) return;
#if defined(__SSE__)
    float r = _mm_cvtss_f32(_mm_rsqrt_ss(_mm_set_ss(l2)));
    r = r * (1.5f - 0.5f * l2 * r * r);
#else
    float r = 1.0f / sqrtf(l2);
#endif
    n[0] *= r; n[1] *= r; n[2] *= r;
}

/* LBS of vertices [lo, hi), one at a time.  nmode 0: no normals; 1: through the palette's 3x3;
 * 2: through nm (J, 3, 4). */
static void lbs_range(const Job *J, const float *pal, const float *nm, int nmode, float *opos, float *onrm, int64_t lo,
                      int64_t hi) {
    const int64_t K = J->ninf;
    for (int64_t v = lo; v < hi; v++) {
        const float *p = J->pos + 3 * v;
        const uint16_t *ji = J->jidx + K * v;
        const float *wv = J->wts + K * v;
        float b[12] = {0};
        for (int64_t k = 0; k < K; k++) {
            const float w = wv[k], *m = pal + 12 * ji[k];
            for (int c = 0; c < 12; c++) b[c] += w * m[c];
        }
        float *o = opos + 3 * v;
        const float x = p[0], y = p[1], z = p[2];
        o[0] = b[0] * x + b[1] * y + b[2] * z + b[3];
        o[1] = b[4] * x + b[5] * y + b[6] * z + b[7];
        o[2] = b[8] * x + b[9] * y + b[10] * z + b[11];
        if (nmode == 0) continue;
        const float *n = J->nrm + 3 * v;
        float *on = onrm + 3 * v;
        if (nmode == 1) {
            on[0] = b[0] * n[0] + b[1] * n[1] + b[2] * n[2];
            on[1] = b[4] * n[0] + b[5] * n[1] + b[6] * n[2];
            on[2] = b[8] * n[0] + b[9] * n[1] + b[10] * n[2];
        } else {
            float c[12] = {0};
            for (int64_t k = 0; k < K; k++) {
                const float w = wv[k], *m = nm + 12 * ji[k];
                for (int q = 0; q < 12; q++) c[q] += w * m[q];
            }
            on[0] = c[0] * n[0] + c[1] * n[1] + c[2] * n[2];
            on[1] = c[4] * n[0] + c[5] * n[1] + c[6] * n[2];
            on[2] = c[8] * n[0] + c[9] * n[1] + c[10] * n[2];
        }
        renorm3(on);
    }
}

#if defined(__GNUC__) || defined(__clang__)
/* Four vertices at a time with 4-wide vectors (GCC / Clang vector extensions; SSE2 or NEON is enough):
 * each palette row is one vector, so blending K influences is 3 multiply-adds per influence; the
 * blended rows of 4 vertices are transposed and applied to the 4 vertices at once. */
typedef float v4f __attribute__((vector_size(16)));
typedef int32_t v4i __attribute__((vector_size(16)));

static inline v4f ld4(const float *p) { v4f v; memcpy(&v, p, 16); return v; }
static inline v4f splat4(float x) { return (v4f){x, x, x, x}; }

/* a, b, c, d: rows of 4 vertices -> columns (a[i] = coefficient i of the 4 vertices) */
static inline void transpose4(v4f *a, v4f *b, v4f *c, v4f *d) {
    v4f A = *a, B = *b, C = *c, D = *d;
    *a = (v4f){A[0], B[0], C[0], D[0]};
    *b = (v4f){A[1], B[1], C[1], D[1]};
    *c = (v4f){A[2], B[2], C[2], D[2]};
    *d = (v4f){A[3], B[3], C[3], D[3]};
}

/* SoA x, y, z of 4 consecutive xyz rows (12 floats) */
static inline void load_soa(const float *p, v4f *x, v4f *y, v4f *z) {
    v4f p0 = ld4(p), p1 = ld4(p + 4), p2 = ld4(p + 8);
    *x = (v4f){p0[0], p0[3], p1[2], p2[1]};
    *y = (v4f){p0[1], p1[0], p1[3], p2[2]};
    *z = (v4f){p0[2], p1[1], p2[0], p2[3]};
}

static inline void store_aos(float *o, v4f x, v4f y, v4f z) {
    v4f a0 = {x[0], y[0], z[0], x[1]}, a1 = {y[1], z[1], x[2], y[2]}, a2 = {z[2], x[3], y[3], z[3]};
    memcpy(o, &a0, 16);
    memcpy(o + 4, &a1, 16);
    memcpy(o + 8, &a2, 16);
}

/* 1 / sqrt(len2) of four lengths (zero lengths give 1: zero rows stay zero).  On x86 the hardware
 * estimate refined by one Newton step (relative error about 1e-7, a fifth of the sqrt + divide). */
static inline v4f inv_length(v4f len2) {
    v4f one = splat4(1.0f);
    v4i zero = len2 <= splat4(0.0f);
    len2 = (v4f)(((v4i)len2 & ~zero) | ((v4i)one & zero));
#if defined(__SSE__)
    v4f r = (v4f)_mm_rsqrt_ps((__m128)len2);
    return r * (splat4(1.5f) - splat4(0.5f) * len2 * r * r);
#else
    for (int i = 0; i < 4; i++) len2[i] = sqrtf(len2[i]);
    return one / len2;
#endif
}

static inline void renorm_soa(v4f *x, v4f *y, v4f *z) {
    v4f inv = inv_length(*x * *x + *y * *y + *z * *z);
    *x *= inv; *y *= inv; *z *= inv;
}

/* The body, inlined with K (0: any) and nmode as constants so that each case compiles to its own loop. */
static inline __attribute__((always_inline)) void lbs_rows_body(const Job *J, const float *pal, const float *nm,
                                                                 const int nmode, const int64_t KC, float *opos,
                                                                 float *onrm, int64_t lo, int64_t hi) {
    const int64_t K = KC ? KC : J->ninf;
    int64_t i = lo;
    for (; i + 4 <= hi; i += 4) {
        v4f R[3][4], N[3][4];
        for (int v = 0; v < 4; v++) {
            const uint16_t *ji = J->jidx + K * (i + v);
            const float *wv = J->wts + K * (i + v);
            v4f r0 = splat4(0.0f), r1 = r0, r2 = r0, n0 = r0, n1 = r0, n2 = r0;
            for (int64_t k = 0; k < K; k++) {
                const v4f w = splat4(wv[k]);
                const float *m = pal + 12 * ji[k];
                r0 += w * ld4(m); r1 += w * ld4(m + 4); r2 += w * ld4(m + 8);
                if (nmode == 2) {
                    const float *q = nm + 12 * ji[k];
                    n0 += w * ld4(q); n1 += w * ld4(q + 4); n2 += w * ld4(q + 8);
                }
            }
            R[0][v] = r0; R[1][v] = r1; R[2][v] = r2;
            if (nmode == 2) { N[0][v] = n0; N[1][v] = n1; N[2][v] = n2; }
        }
        for (int r = 0; r < 3; r++) transpose4(&R[r][0], &R[r][1], &R[r][2], &R[r][3]);
        v4f X, Y, Z, O[3];
        load_soa(J->pos + 3 * i, &X, &Y, &Z);
        for (int r = 0; r < 3; r++) O[r] = R[r][0] * X + R[r][1] * Y + R[r][2] * Z + R[r][3];
        store_aos(opos + 3 * i, O[0], O[1], O[2]);
        if (nmode == 0) continue;
        if (nmode == 2)
            for (int r = 0; r < 3; r++) transpose4(&N[r][0], &N[r][1], &N[r][2], &N[r][3]);
        load_soa(J->nrm + 3 * i, &X, &Y, &Z);
        for (int r = 0; r < 3; r++) {
            const v4f *C = nmode == 2 ? N[r] : R[r];
            O[r] = C[0] * X + C[1] * Y + C[2] * Z;
        }
        renorm_soa(&O[0], &O[1], &O[2]);
        store_aos(onrm + 3 * i, O[0], O[1], O[2]);
    }
    if (i < hi) lbs_range(J, pal, nm, nmode, opos, onrm, i, hi);
}

#define LBS_CASE(NM, KK) lbs_rows_body(J, pal, nm, NM, KK, opos, onrm, lo, hi)

static void lbs_rows(const Job *J, const float *pal, const float *nm, int nmode, float *opos, float *onrm, int64_t lo,
                     int64_t hi) {
    const int64_t K = J->ninf;
    if (K == 4) {
        if (nmode == 0) LBS_CASE(0, 4); else if (nmode == 1) LBS_CASE(1, 4); else LBS_CASE(2, 4);
    } else if (K == 3) {
        if (nmode == 0) LBS_CASE(0, 3); else if (nmode == 1) LBS_CASE(1, 3); else LBS_CASE(2, 3);
    } else if (K == 2) {
        if (nmode == 0) LBS_CASE(0, 2); else if (nmode == 1) LBS_CASE(1, 2); else LBS_CASE(2, 2);
    } else {
        if (nmode == 0) LBS_CASE(0, 0); else if (nmode == 1) LBS_CASE(1, 0); else LBS_CASE(2, 0);
    }
}
#else
static void lbs_rows(const Job *J, const float *pal, const float *nm, int nmode, float *opos, float *onrm, int64_t lo,
                     int64_t hi) {
    lbs_range(J, pal, nm, nmode, opos, onrm, lo, hi);
}
#endif

/* Dual quaternions (J, 12: real xyzw, dual xyzw, uniform scale, 3 unused) of the palette's rigid parts
 * (rotation from the 3x3 with the cube root of its determinant, the uniform scale, removed). */
static void palette_dq(const float *pal, int64_t nj, float *dq) {
    for (int64_t j = 0; j < nj; j++) {
        const float *m = pal + 12 * j;
        double a[3][3];
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) a[r][c] = m[4 * r + c];
        }
        double sc = cbrt(a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]));
        if (sc != 0)
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) a[r][c] /= sc;
        double tr = a[0][0] + a[1][1] + a[2][2], x, y, z, w;
        if (tr > 0) {
            double s = sqrt(tr + 1.0) * 2;
            w = 0.25 * s; x = (a[2][1] - a[1][2]) / s; y = (a[0][2] - a[2][0]) / s; z = (a[1][0] - a[0][1]) / s;
        } else if (a[0][0] > a[1][1] && a[0][0] > a[2][2]) {
            double s = sqrt(1.0 + a[0][0] - a[1][1] - a[2][2]) * 2;
            w = (a[2][1] - a[1][2]) / s; x = 0.25 * s; y = (a[0][1] + a[1][0]) / s; z = (a[0][2] + a[2][0]) / s;
        } else if (a[1][1] > a[2][2]) {
            double s = sqrt(1.0 + a[1][1] - a[0][0] - a[2][2]) * 2;
            w = (a[0][2] - a[2][0]) / s; x = (a[0][1] + a[1][0]) / s; y = 0.25 * s; z = (a[1][2] + a[2][1]) / s;
        } else {
            double s = sqrt(1.0 + a[2][2] - a[0][0] - a[1][1]) * 2;
            w = (a[1][0] - a[0][1]) / s; x = (a[0][2] + a[2][0]) / s; y = (a[1][2] + a[2][1]) / s; z = 0.25 * s;
        }
        double n = sqrt(x * x + y * y + z * z + w * w);
        x /= n; y /= n; z /= n; w /= n;
        double tx = m[3], ty = m[7], tz = m[11];
        /* dual = 0.5 * (t, 0) * real */
        float *o = dq + 12 * j;
        o[8] = (float)sc; o[9] = 0.0f; o[10] = 0.0f; o[11] = 0.0f;
        o[0] = (float)x; o[1] = (float)y; o[2] = (float)z; o[3] = (float)w;
        o[4] = (float)(0.5 * (tx * w + ty * z - tz * y));
        o[5] = (float)(0.5 * (-tx * z + ty * w + tz * x));
        o[6] = (float)(0.5 * (tx * y - ty * x + tz * w));
        o[7] = (float)(-0.5 * (tx * x + ty * y + tz * z));
    }
}

/* Dual-quaternion skinning of [lo, hi): blend with the sign of the first influence, normalise, apply. */
static void dqs_range(const Job *J, const float *dq, float *opos, float *onrm, int64_t lo, int64_t hi) {
    const int64_t K = J->ninf;
    for (int64_t v = lo; v < hi; v++) {
        const uint16_t *ji = J->jidx + K * v;
        const float *wv = J->wts + K * v;
        const float *q0 = dq + 12 * ji[0];
        float b[8] = {0}, s = 0.0f;
        for (int64_t k = 0; k < K; k++) {
            const float *q = dq + 12 * ji[k];
            float w = wv[k];
            s += w * q[8];
            w = q[0] * q0[0] + q[1] * q0[1] + q[2] * q0[2] + q[3] * q0[3] < 0 ? -w : w;
            for (int c = 0; c < 8; c++) b[c] += w * q[c];
        }
        float len = sqrtf(b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3]);
        if (len > 0) { float r = 1.0f / len; for (int c = 0; c < 8; c++) b[c] *= r; }
        const float x = b[0], y = b[1], z = b[2], w = b[3];
        const float dx = b[4], dy = b[5], dz = b[6], dw = b[7];
        /* rotation matrix of the real part, translation 2 * (dual * conj(real)).xyz */
        const float r00 = 1 - 2 * (y * y + z * z), r01 = 2 * (x * y - w * z), r02 = 2 * (x * z + w * y);
        const float r10 = 2 * (x * y + w * z), r11 = 1 - 2 * (x * x + z * z), r12 = 2 * (y * z - w * x);
        const float r20 = 2 * (x * z - w * y), r21 = 2 * (y * z + w * x), r22 = 1 - 2 * (x * x + y * y);
        const float tx = 2 * (-dw * x + dx * w - dy * z + dz * y);
        const float ty = 2 * (-dw * y + dx * z + dy * w - dz * x);
        const float tz = 2 * (-dw * z - dx * y + dy * x + dz * w);
        const float *p = J->pos + 3 * v;
        const float px = p[0] * s, py = p[1] * s, pz = p[2] * s;
        float *o = opos + 3 * v;
        o[0] = r00 * px + r01 * py + r02 * pz + tx;
        o[1] = r10 * px + r11 * py + r12 * pz + ty;
        o[2] = r20 * px + r21 * py + r22 * pz + tz;
        if (!onrm) continue;
        const float *n = J->nrm + 3 * v;
        float *on = onrm + 3 * v;
        on[0] = r00 * n[0] + r01 * n[1] + r02 * n[2];
        on[1] = r10 * n[0] + r11 * n[1] + r12 * n[2];
        on[2] = r20 * n[0] + r21 * n[1] + r22 * n[2];
        renorm3(on);
    }
}

#if defined(__GNUC__) || defined(__clang__)
/* w with its sign flipped where dot(a, b) < 0, in every lane: compare and mask, no branch (the hemisphere of
 * random influences is a coin toss that a branch predictor loses half of the time) */
static inline v4f flip_if_opposite(v4f a, v4f b, float w) {
    v4f p = a * b;
    p += __builtin_shuffle(p, (v4i){1, 0, 3, 2});
    p += __builtin_shuffle(p, (v4i){2, 3, 0, 1});
    const v4i neg = (p < splat4(0.0f)) & (v4i){INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN};
    return (v4f)((v4i)splat4(w) ^ neg);
}

/* DQS of four vertices at a time: each influence's real and dual quaternion is one vector each (blended
 * with the weight, its sign taken from the real part's dot with the first influence: a select, not a
 * branch), the four blended pairs are transposed to lanes = vertices, and normalising, the rotation
 * matrix, the translation, the scale and both transforms run on the four vertices at once.  The same
 * quantities as dqs_range (whose sqrt and divide become the reciprocal square root of inv_length). */
static inline __attribute__((always_inline)) void dqs_rows_body(const Job *J, const float *dq, const int64_t KC,
                                                                 float *opos, float *onrm, int64_t lo, int64_t hi) {
    const int64_t K = KC ? KC : J->ninf;
    const v4f two = splat4(2.0f), one = splat4(1.0f);
    int64_t i = lo;
    for (; i + 4 <= hi; i += 4) {
        v4f R[4], D[4];
        v4f S;
        for (int v = 0; v < 4; v++) {
            const uint16_t *ji = J->jidx + K * (i + v);
            const float *wv = J->wts + K * (i + v);
            const float *q0 = dq + 12 * ji[0];
            const v4f r0 = ld4(q0), w0 = splat4(wv[0]);
            v4f br = w0 * r0, bd = w0 * ld4(q0 + 4);
            float s = wv[0] * q0[8];
            for (int64_t k = 1; k < K; k++) {
                const float *q = dq + 12 * ji[k];
                const v4f r = ld4(q);
                const float w = wv[k];
                s += w * q[8];
                const v4f W = flip_if_opposite(r, r0, w);
                br += W * r;
                bd += W * ld4(q + 4);
            }
            R[v] = br; D[v] = bd; S[v] = s;
        }
        transpose4(&R[0], &R[1], &R[2], &R[3]);
        transpose4(&D[0], &D[1], &D[2], &D[3]);
        const v4f inv = inv_length(R[0] * R[0] + R[1] * R[1] + R[2] * R[2] + R[3] * R[3]);
        const v4f x = R[0] * inv, y = R[1] * inv, z = R[2] * inv, w = R[3] * inv;
        const v4f dx = D[0] * inv, dy = D[1] * inv, dz = D[2] * inv, dw = D[3] * inv;
        const v4f xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z;
        const v4f wx = w * x, wy = w * y, wz = w * z;
        const v4f r00 = one - two * (yy + zz), r01 = two * (xy - wz), r02 = two * (xz + wy);
        const v4f r10 = two * (xy + wz), r11 = one - two * (xx + zz), r12 = two * (yz - wx);
        const v4f r20 = two * (xz - wy), r21 = two * (yz + wx), r22 = one - two * (xx + yy);
        const v4f tx = two * (dx * w - dw * x - dy * z + dz * y);
        const v4f ty = two * (dx * z - dw * y + dy * w - dz * x);
        const v4f tz = two * (dy * x - dw * z - dx * y + dz * w);
        v4f X, Y, Z;
        load_soa(J->pos + 3 * i, &X, &Y, &Z);
        X *= S; Y *= S; Z *= S;
        store_aos(opos + 3 * i, r00 * X + r01 * Y + r02 * Z + tx, r10 * X + r11 * Y + r12 * Z + ty,
                  r20 * X + r21 * Y + r22 * Z + tz);
        if (!onrm) continue;
        load_soa(J->nrm + 3 * i, &X, &Y, &Z);
        v4f nx = r00 * X + r01 * Y + r02 * Z, ny = r10 * X + r11 * Y + r12 * Z, nz = r20 * X + r21 * Y + r22 * Z;
        renorm_soa(&nx, &ny, &nz);
        store_aos(onrm + 3 * i, nx, ny, nz);
    }
    if (i < hi) dqs_range(J, dq, opos, onrm, i, hi);
}

static void dqs_rows(const Job *J, const float *dq, float *opos, float *onrm, int64_t lo, int64_t hi) {
    switch (J->ninf) {
    case 4: dqs_rows_body(J, dq, 4, opos, onrm, lo, hi); break;
    case 3: dqs_rows_body(J, dq, 3, opos, onrm, lo, hi); break;
    case 2: dqs_rows_body(J, dq, 2, opos, onrm, lo, hi); break;
    case 1: dqs_rows_body(J, dq, 1, opos, onrm, lo, hi); break;
    default: dqs_rows_body(J, dq, 0, opos, onrm, lo, hi); break;
    }
}
#else
static void dqs_rows(const Job *J, const float *dq, float *opos, float *onrm, int64_t lo, int64_t hi) {
    dqs_range(J, dq, opos, onrm, lo, hi);
}
#endif

/* skin_job(positions, normals, joints, weights, palette, out_pos, out_nrm, method, characters):
 * palette (C, J, 3, 4), outputs (C, V, 3): every character skinned with its own palette. */
static PyObject *skin_job(PyObject *self, PyObject *args) {
    PyObject *o[7];
    int method;
    long long nch;
    if (!PyArg_ParseTuple(args, "OOOOOOOiL", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &method, &nch)) return NULL;
    if (nch < 1) { PyErr_SetString(PyExc_ValueError, "characters: at least 1"); return NULL; }
    Job *J = job_new(K_SKIN);
    if (!J) return NULL;
    Py_ssize_t nv3, nvk, npal12;
    void *p;
    if (method != SKIN_LBS && method != SKIN_DQS) { PyErr_SetString(PyExc_ValueError, "method: 0 (lbs) or 1 (dqs)"); goto fail; }
    J->method = method;
    if (take(J, o[0], "positions", 'f', 4, -1, 0, 0, &p, &nv3) < 0) goto fail;
    if (nv3 % 3) { PyErr_SetString(PyExc_ValueError, "positions: must be (V, 3)"); goto fail; }
    J->pos = p; J->nv = nv3 / 3;
    if (take(J, o[1], "normals", 'f', 4, nv3, 0, 1, &p, NULL) < 0) goto fail;
    J->nrm = p;
    if (take(J, o[2], "joints", 'u', 2, -1, 0, 0, &p, &nvk) < 0) goto fail;
    J->jidx = p;
    J->ninf = J->nv ? nvk / J->nv : 0;
    if (J->ninf * J->nv != nvk || (J->nv && J->ninf < 1)) { PyErr_SetString(PyExc_ValueError, "joints: must be (V, K)"); goto fail; }
    if (take(J, o[3], "weights", 'f', 4, nvk, 0, 0, &p, NULL) < 0) goto fail;
    J->wts = p;
    if (take(J, o[4], "palette", 'f', 4, -1, 0, 0, &p, &npal12) < 0) goto fail;
    if (npal12 % (12 * nch)) { PyErr_SetString(PyExc_ValueError, "palette: must be (C, J, 3, 4)"); goto fail; }
    J->pal = p; J->npal = npal12 / 12 / nch; J->nc = nch;
    if (take(J, o[5], "out_pos", 'f', 4, nv3 * nch, 1, 0, &p, NULL) < 0) goto fail;
    J->opos = p;
    if (take(J, o[6], "out_nrm", 'f', 4, nv3 * nch, 1, J->nrm == NULL, &p, NULL) < 0) goto fail;
    J->onrm = p;
    if (!J->nrm) J->onrm = NULL;
    int64_t bad = 0;
    for (int64_t i = 0; i < nvk; i++) bad += J->jidx[i] >= J->npal;
    if (bad) {
        PyErr_Format(PyExc_ValueError, "linear_blend: %lld joint indices outside the palette of %lld", (long long)bad,
                     (long long)J->npal);
        goto fail;
    }
    J->nmat = malloc(sizeof(float) * 12 * (size_t)(J->npal ? J->npal : 1) * (size_t)nch);
    J->dq = malloc(sizeof(float) * 12 * (size_t)(J->npal ? J->npal : 1) * (size_t)nch);
    J->cmodes = malloc(sizeof(int) * (size_t)nch);
    if (!J->nmat || !J->dq || !J->cmodes) { PyErr_NoMemory(); goto fail; }
    return (PyObject *)J;
fail:
    Py_DECREF(J);
    return NULL;
}

/* Skin every character (palette c -> output c).  Returns the normal mode of the last character
 * (0 none, 1 through the palette, 2 inverse transpose; 3 dqs). */
static int run_skin(Job *J, int threads) {
    const int64_t n = J->nv, nj = J->npal, nch = J->nc;
    int mode = 0;
    int *modes = J->cmodes;
    for (int64_t c = 0; c < nch; c++) { /* per character: the normal path and its matrices */
        const float *pal = J->pal + c * nj * 12;
        if (J->method == SKIN_DQS) { palette_dq(pal, nj, J->dq + c * nj * 12); modes[c] = 3; continue; }
        modes[c] = !J->nrm ? 0 : (palette_rigid(pal, nj) ? 1 : 2);
        if (modes[c] == 2) normal_matrices(pal, nj, J->nmat + c * nj * 12);
    }
    const int64_t pieces = threads <= 1 ? 1 : (int64_t)threads * 4, total = nch * pieces;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
    for (int64_t q = 0; q < total; q++) {
        /* pieces of whole 4-vertex blocks (the last piece takes the rest): the same bits on any thread count */
        const int64_t c = q / pieces, k = q % pieces, lo = (n * k / pieces) & ~(int64_t)3;
        const int64_t hi = k + 1 == pieces ? n : (n * (k + 1) / pieces) & ~(int64_t)3;
        const float *pal = J->pal + c * nj * 12;
        float *opos = J->opos + c * n * 3, *onrm = J->onrm ? J->onrm + c * n * 3 : NULL;
        if (modes[c] == 3) dqs_rows(J, J->dq + c * nj * 12, opos, onrm, lo, hi);
        else lbs_rows(J, pal, J->nmat + c * nj * 12, modes[c], opos, onrm, lo, hi);
    }
    mode = nch ? modes[nch - 1] : 0;
    return mode;
}

/* ------------------------------------------------------------------ morph and rigid */

/* morph_job(base, targets, out, renormalize): out = base + w0 * targets[f0] + w1 * targets[f1]. */
static PyObject *morph_job(PyObject *self, PyObject *args) {
    PyObject *o[3];
    int renorm;
    if (!PyArg_ParseTuple(args, "OOOp", &o[0], &o[1], &o[2], &renorm)) return NULL;
    Job *J = job_new(K_MORPH);
    if (!J) return NULL;
    Py_ssize_t nv3, nt;
    void *p;
    if (take(J, o[0], "base", 'f', 4, -1, 0, 0, &p, &nv3) < 0) goto fail;
    J->pos = p; J->nv = nv3;
    if (take(J, o[1], "targets", 'f', 4, -1, 0, 0, &p, &nt) < 0) goto fail;
    J->targets = p;
    J->ntargets = nv3 ? nt / nv3 : 0;
    if (nv3 && J->ntargets * nv3 != nt) { PyErr_SetString(PyExc_ValueError, "targets: must be (M, V, 3)"); goto fail; }
    if (take(J, o[2], "out", 'f', 4, nv3, 1, 0, &p, NULL) < 0) goto fail;
    J->opos = p;
    J->method = renorm;
    return (PyObject *)J;
fail:
    Py_DECREF(J);
    return NULL;
}

/* restrict: the output never overlaps the inputs here (a morph in place goes through out == base, handled
 * by the caller binding a separate job whose base is the output), so the loops vectorise */
static NOINLINE void morph_range(const float *base, const float *restrict t0, const float *restrict t1, float w0, float w1,
                        float *out, int64_t lo, int64_t hi) {
    if (t1) for (int64_t i = lo; i < hi; i++) out[i] = (base[i] + w0 * t0[i]) + w1 * t1[i];
    else if (t0) for (int64_t i = lo; i < hi; i++) out[i] = base[i] + w0 * t0[i];
    else if (out != base) memcpy(out + lo, base + lo, sizeof(float) * (size_t)(hi - lo));
}

static NOINLINE void lerp_range(const float *restrict f0, const float *restrict f1, const float a, float *restrict out, int64_t lo,
                       int64_t hi) {
    for (int64_t i = lo; i < hi; i++) out[i] = (f1[i] - f0[i]) * a + f0[i];
}

/* Unit rows of (n3 / 3, 3) floats in place (zero rows stay zero); four rows at a time where vectors exist. */
/* out = (f1 - f0) * a + f0 over n floats, the GIL released, split over th threads when th > 1. */
static void lerp_threaded(const float *f0, const float *f1, float a, float *out, int64_t n, int th) {
    Py_BEGIN_ALLOW_THREADS
    if (th <= 1) lerp_range(f0, f1, a, out, 0, n);
    else {
#pragma omp parallel for num_threads(th) schedule(static)
        for (int c = 0; c < th; c++) lerp_range(f0, f1, a, out, n * c / th, n * (c + 1) / th);
    }
    Py_END_ALLOW_THREADS
}

static NOINLINE void renorm_rows(float *rows, int64_t n3) {
    int64_t v = 0;
#if defined(__GNUC__) || defined(__clang__)
    for (; v + 12 <= n3; v += 12) {
        v4f x, y, z;
        load_soa(rows + v, &x, &y, &z);
        renorm_soa(&x, &y, &z);
        store_aos(rows + v, x, y, z);
    }
#endif
    for (; v + 2 < n3; v += 3) renorm3(rows + v);
}


/* ------------------------------------------------------------------ frames (vertex animation) */

/* frames_job(times, times32, frames, linear, weights, base, targets, out, nbase, ntargets, nout): a weights
 * channel whose key k selects morph target frames[k] (one-hot keys, Sampler.frames), bound with its mesh:
 * run(t, threads) finds t's key interval (the one found last is tried first), writes the (M,) weights
 * (1 - a for the first frame in play, a for the second, 0 elsewhere), and
 *   out  = base + (1 - a) * targets[f0] + a * targets[f1]
 *   nout = unit(nbase + (1 - a) * ntargets[f0] + a * ntargets[f1])   (nbase None: no normals)
 * the same arithmetic as a morph job pair and renorm_rows, in one pass over each array. */
static PyObject *frames_job(PyObject *self, PyObject *args) {
    PyObject *o[10];
    int linear;
    if (!PyArg_ParseTuple(args, "OOOpOOOOOOO", &o[0], &o[1], &o[2], &linear, &o[3], &o[4], &o[5], &o[6], &o[7], &o[8],
                          &o[9]))
        return NULL;
    Job *J = job_new(K_FRAMES);
    if (!J) return NULL;
    Py_ssize_t nk, nw, nv3;
    void *p;
    if (take(J, o[0], "times", 'f', 8, -1, 0, 0, &p, &nk) < 0) goto fail;
    J->ktimes = p; J->nk = nk;
    if (nk < 1) { PyErr_SetString(PyExc_ValueError, "times: at least one key"); goto fail; }
    if (take(J, o[1], "times32", 'f', 4, nk, 0, 0, &p, NULL) < 0) goto fail;
    J->ktimes32 = p;
    if (take(J, o[2], "frames", 'i', 8, nk, 0, 0, &p, NULL) < 0) goto fail;
    J->kframes = p;
    J->method = linear;
    if (take(J, o[3], "weights", 'f', 8, -1, 1, 0, &p, &nw) < 0) goto fail;
    J->wout = p; J->nw = nw;
    if (take(J, o[4], "base", 'f', 4, -1, 0, 0, &p, &nv3) < 0) goto fail;
    J->pos = p; J->nv = nv3;
    if (nv3 % 3) { PyErr_SetString(PyExc_ValueError, "base: must be (V, 3)"); goto fail; }
    if (take(J, o[5], "targets", 'f', 4, nw * nv3, 0, 0, &p, NULL) < 0) goto fail;
    J->targets = p; J->ntargets = nw;
    if (take(J, o[6], "out", 'f', 4, nv3, 1, 0, &p, NULL) < 0) goto fail;
    J->opos = p;
    if (take(J, o[7], "nbase", 'f', 4, nv3, 0, 1, &p, NULL) < 0) goto fail;
    J->nrm = p;
    if (take(J, o[8], "ntargets", 'f', 4, nw * nv3, 0, J->nrm == NULL, &p, NULL) < 0) goto fail;
    J->ntarg = J->nrm ? p : NULL;
    if (take(J, o[9], "nout", 'f', 4, nv3, 1, J->nrm == NULL, &p, NULL) < 0) goto fail;
    J->onrm = J->nrm ? p : NULL;
    for (int64_t k = 0; k < nk; k++)
        if (J->kframes[k] < 0 || J->kframes[k] >= nw) {
            PyErr_Format(PyExc_ValueError, "frames: key %lld selects target %lld of %lld", (long long)k,
                         (long long)J->kframes[k], (long long)nw);
            goto fail;
        }
    for (int64_t k = 1; k < nk; k++)
        if (!(J->ktimes[k] >= J->ktimes[k - 1])) { PyErr_SetString(PyExc_ValueError, "times: must not decrease"); goto fail; }
    J->cursor = calloc(1, sizeof(int32_t));
    if (!J->cursor) { PyErr_NoMemory(); goto fail; }
    J->fresh = 1;
    J->prev0 = J->prev1 = -1;
    return (PyObject *)J;
fail:
    Py_DECREF(J);
    return NULL;
}

/* out = unit(base + w0 * t0 (+ w1 * t1)) over rows [lo, hi) (multiples of 4 rows but the last piece):
 * four rows (12 floats, three vectors) at a time, the squared lengths gathered with shuffles. */
static NOINLINE void lerp_unit_range(const float *restrict base, const float *restrict t0, const float *restrict t1,
                                     float w0, float w1, float *restrict out, int64_t lo, int64_t hi) {
    int64_t v = lo;
#if defined(__GNUC__) || defined(__clang__)
    const v4f W0 = splat4(w0), W1 = splat4(w1);
    for (; v + 4 <= hi; v += 4) {
        const int64_t i = 3 * v;
        v4f p[3];
        for (int r = 0; r < 3; r++) {
            p[r] = ld4(base + i + 4 * r) + W0 * ld4(t0 + i + 4 * r);
            if (t1) p[r] = p[r] + W1 * ld4(t1 + i + 4 * r);
        }
        const v4f s0 = p[0] * p[0], s1 = p[1] * p[1], s2 = p[2] * p[2];
        const v4f a = __builtin_shuffle(__builtin_shuffle(s0, s1, (v4i){0, 3, 6, 7}), s2, (v4i){0, 1, 2, 5});
        const v4f b = __builtin_shuffle(__builtin_shuffle(s0, s1, (v4i){1, 4, 7, 7}), s2, (v4i){0, 1, 2, 6});
        const v4f c = __builtin_shuffle(__builtin_shuffle(s0, s1, (v4i){2, 5, 5, 5}), s2, (v4i){0, 1, 4, 7});
        const v4f inv = inv_length((a + b) + c);
        p[0] *= __builtin_shuffle(inv, (v4i){0, 0, 0, 1});
        p[1] *= __builtin_shuffle(inv, (v4i){1, 1, 2, 2});
        p[2] *= __builtin_shuffle(inv, (v4i){2, 3, 3, 3});
        memcpy(out + i, &p[0], 16);
        memcpy(out + i + 4, &p[1], 16);
        memcpy(out + i + 8, &p[2], 16);
    }
#endif
    for (; v < hi; v++) {
        float *o = out + 3 * v;
        for (int c = 0; c < 3; c++) {
            const int64_t i = 3 * v + c;
            o[c] = t1 ? (base[i] + w0 * t0[i]) + w1 * t1[i] : base[i] + w0 * t0[i];
        }
        renorm3(o);
    }
}

static void run_frames(Job *J, double t, int threads) {
    int64_t i0, i1;
    double a, dt;
    segment(J->ktimes, J->ktimes32, 0, J->nk, t, J->cursor, &i0, &i1, &a, &dt);
    if (!J->method) a = 0.0;
    const int64_t f0 = J->kframes[i0], f1 = J->kframes[i1];
    if (J->fresh) { for (int64_t m = 0; m < J->nw; m++) J->wout[m] = 0.0; J->fresh = 0; }
    if (J->prev0 >= 0) J->wout[J->prev0] = 0.0;
    if (J->prev1 >= 0) J->wout[J->prev1] = 0.0;
    const float *t0 = J->targets + f0 * J->nv, *t1 = NULL, *n0 = J->ntarg ? J->ntarg + f0 * J->nv : NULL, *n1 = NULL;
    float w0 = 1.0f, w1 = 0.0f;
    if (a == 0.0 || f0 == f1) {
        J->wout[f0] = 1.0;
        J->prev0 = f0; J->prev1 = -1;
    } else {
        J->wout[f0] = 1.0 - a;
        J->wout[f1] = a;
        J->prev0 = f0; J->prev1 = f1;
        w0 = (float)(1.0 - a); w1 = (float)a;
        t1 = J->targets + f1 * J->nv;
        if (n0) n1 = J->ntarg + f1 * J->nv;
    }
    const int64_t rows = J->nv / 3;
    if (threads <= 1) {
        morph_range(J->pos, t0, t1, w0, w1, J->opos, 0, 3 * rows);
        if (n0) lerp_unit_range(J->nrm, n0, n1, w0, w1, J->onrm, 0, rows);
        return;
    }
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int c = 0; c < threads; c++) { /* pieces of whole 4-row blocks: the same bits as one thread */
        const int64_t lo = (rows * c / threads) & ~(int64_t)3;
        const int64_t hi = c + 1 == threads ? rows : (rows * (c + 1) / threads) & ~(int64_t)3;
        morph_range(J->pos, t0, t1, w0, w1, J->opos, 3 * lo, 3 * hi);
        if (n0) lerp_unit_range(J->nrm, n0, n1, w0, w1, J->onrm, lo, hi);
    }
}

/* rigid_job(positions, normals, world, node, out_pos, out_nrm): the node's world matrix applied. */
static PyObject *rigid_job(PyObject *self, PyObject *args) {
    PyObject *o[5];
    long long node;
    if (!PyArg_ParseTuple(args, "OOOLOO", &o[0], &o[1], &o[2], &node, &o[3], &o[4])) return NULL;
    Job *J = job_new(K_RIGID);
    if (!J) return NULL;
    Py_ssize_t nv3, nw;
    void *p;
    if (take(J, o[0], "positions", 'f', 4, -1, 0, 0, &p, &nv3) < 0) goto fail;
    J->pos = p; J->nv = nv3 / 3;
    if (nv3 % 3) { PyErr_SetString(PyExc_ValueError, "positions: must be (V, 3)"); goto fail; }
    if (take(J, o[1], "normals", 'f', 4, nv3, 0, 1, &p, NULL) < 0) goto fail;
    J->nrm = p;
    if (take(J, o[2], "world", 'f', 8, -1, 0, 0, &p, &nw) < 0) goto fail;
    J->mat = p;
    if (node < 0 || (node + 1) * 16 > nw) { PyErr_SetString(PyExc_ValueError, "node: outside the world matrices"); goto fail; }
    J->node = node;
    if (take(J, o[3], "out_pos", 'f', 4, nv3, 1, 0, &p, NULL) < 0) goto fail;
    J->opos = p;
    if (take(J, o[4], "out_nrm", 'f', 4, nv3, 1, J->nrm == NULL, &p, NULL) < 0) goto fail;
    J->onrm = J->nrm ? p : NULL;
    return (PyObject *)J;
fail:
    Py_DECREF(J);
    return NULL;
}

static NOINLINE void run_rigid(const Job *J, const float *src_pos, const float *src_nrm) {
    const double *M = J->mat + 16 * J->node;
    float m[12];
    for (int c = 0; c < 12; c++) m[c] = (float)M[c];
    for (int64_t v = 0; v < J->nv; v++) {
        const float *p = src_pos + 3 * v;
        float *o = J->opos + 3 * v;
        const float x = p[0], y = p[1], z = p[2];
        o[0] = m[0] * x + m[1] * y + m[2] * z + m[3];
        o[1] = m[4] * x + m[5] * y + m[6] * z + m[7];
        o[2] = m[8] * x + m[9] * y + m[10] * z + m[11];
    }
    if (!J->onrm) return;
    float pal[12];
    memcpy(pal, m, sizeof pal);
    float nm[12];
    int orthonormal = palette_rigid(pal, 1) && fabsf(m[0] * m[0] + m[4] * m[4] + m[8] * m[8] - 1.0f) < 1e-6f;
    if (orthonormal) for (int r = 0; r < 3; r++) for (int c = 0; c < 4; c++) nm[4 * r + c] = c < 3 ? m[4 * r + c] : 0.0f;
    else normal_matrices(pal, 1, nm);
    for (int64_t v = 0; v < J->nv; v++) {
        const float *n = src_nrm + 3 * v;
        float *o = J->onrm + 3 * v;
        o[0] = nm[0] * n[0] + nm[1] * n[1] + nm[2] * n[2];
        o[1] = nm[4] * n[0] + nm[5] * n[1] + nm[6] * n[2];
        o[2] = nm[8] * n[0] + nm[9] * n[1] + nm[10] * n[2];
        if (!orthonormal) renorm3(o);
    }
}

/* ------------------------------------------------------------------ Job.run */

static int arg_int(PyObject *o, long long *v) {
    *v = PyLong_AsLongLong(o);
    return (*v == -1 && PyErr_Occurred()) ? -1 : 0;
}

static int arg_float(PyObject *o, double *v) {
    *v = PyFloat_AsDouble(o);
    return (*v == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* pose:  run(threads) over the bound times;  run1(t) one character at t (times[0] ignored)
 * skin:  run(threads) -> normal mode;  morph: run(f0, w0, f1, w1, threads), f < 0 = unused;
 * rigid: run(); rigid from other sources: run_from(job) uses another job's output positions. */
static PyObject *job_run(Job *J, PyObject *const *args, Py_ssize_t n) {
    long long threads = 1;
    int mode = 0;
    if (J->kind == K_POSE) {
        if (n > 1) { PyErr_SetString(PyExc_TypeError, "run(threads=1)"); return NULL; }
        if (n == 1 && arg_int(args[0], &threads) < 0) return NULL;
        int th = clamp_threads(threads);
        if (th > J->max_threads) th = (int)J->max_threads;
        Py_BEGIN_ALLOW_THREADS
        run_pose(J, J->times, J->nc, th);
        Py_END_ALLOW_THREADS
        Py_RETURN_NONE;
    }
    if (J->kind == K_SKIN) {
        if (n > 1) { PyErr_SetString(PyExc_TypeError, "run(threads=1)"); return NULL; }
        if (n == 1 && arg_int(args[0], &threads) < 0) return NULL;
        int th = clamp_threads(threads);
        Py_BEGIN_ALLOW_THREADS
        mode = run_skin(J, th);
        Py_END_ALLOW_THREADS
        return PyLong_FromLong(mode);
    }
    if (J->kind == K_MORPH) {
        long long f0, f1;
        double w0, w1;
        if (n < 4 || n > 5) { PyErr_SetString(PyExc_TypeError, "run(f0, w0, f1, w1, threads=1)"); return NULL; }
        if (arg_int(args[0], &f0) < 0 || arg_float(args[1], &w0) < 0 || arg_int(args[2], &f1) < 0 ||
            arg_float(args[3], &w1) < 0 || (n == 5 && arg_int(args[4], &threads) < 0))
            return NULL;
        if (f0 >= J->ntargets || f1 >= J->ntargets) { PyErr_SetString(PyExc_IndexError, "morph: target index out of range"); return NULL; }
        const float *t0 = f0 >= 0 ? J->targets + f0 * J->nv : NULL;
        const float *t1 = f1 >= 0 ? J->targets + f1 * J->nv : NULL;
        if (!t0 && t1) { t0 = t1; w0 = w1; t1 = NULL; }
        int th = clamp_threads(threads);
        int64_t nv = J->nv;
        float fw0 = (float)w0, fw1 = (float)w1;
        Py_BEGIN_ALLOW_THREADS
        if (th <= 1) morph_range(J->pos, t0, t1, fw0, fw1, J->opos, 0, nv);
        else {
#pragma omp parallel for num_threads(th) schedule(static)
            for (int c = 0; c < th; c++) morph_range(J->pos, t0, t1, fw0, fw1, J->opos, nv * c / th, nv * (c + 1) / th);
        }
        if (J->method) renorm_rows(J->opos, nv);
        Py_END_ALLOW_THREADS
        Py_RETURN_NONE;
    }
    if (J->kind == K_FRAMES) {
        double t;
        if (n < 1 || n > 2) { PyErr_SetString(PyExc_TypeError, "run(t, threads=1)"); return NULL; }
        if (arg_float(args[0], &t) < 0 || (n == 2 && arg_int(args[1], &threads) < 0)) return NULL;
        if (t != t) { PyErr_SetString(PyExc_ValueError, "frames: time is NaN"); return NULL; }
        const int th = clamp_threads(threads);
        if (th > 1) {
            Py_BEGIN_ALLOW_THREADS
            run_frames(J, t, th);
            Py_END_ALLOW_THREADS
        } else {
            run_frames(J, t, 1); /* a few microseconds: not worth releasing the GIL */
        }
        Py_RETURN_NONE;
    }
    if (J->kind == K_RIGID) {
        Py_BEGIN_ALLOW_THREADS
        run_rigid(J, J->pos, J->nrm);
        Py_END_ALLOW_THREADS
        Py_RETURN_NONE;
    }
    PyErr_SetString(PyExc_RuntimeError, "unknown job");
    return NULL;
}

/* pose job, one character: run1(t) writes the outputs of character 0 at time t. */
static PyObject *job_run1(Job *J, PyObject *arg) {
    if (J->kind != K_POSE || J->nc < 1) { PyErr_SetString(PyExc_TypeError, "run1: a pose job with a character"); return NULL; }
    double t;
    if (arg_float(arg, &t) < 0) return NULL;
    pose_character(J, 0, t, J->scratch);
    Py_RETURN_NONE;
}

static PyMethodDef job_methods[] = {
    {"run", (PyCFunction)(void (*)(void))job_run, METH_FASTCALL, "Run the job with its bound arrays."},
    {"run1", (PyCFunction)job_run1, METH_O, "Pose job: one character at time t (seconds)."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject JobType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "animkit._native.Job",
    .tp_basicsize = sizeof(Job),
    .tp_dealloc = (destructor)job_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A kernel bound to its arrays (see animkit.anim.kernels).",
    .tp_methods = job_methods,
};

/* ------------------------------------------------------------------ one-shot functions */

/* lerp(f0, f1, alpha, out, threads): out = (f1 - f0) * alpha + f0 over flat float32 arrays. */
static PyObject *lerp(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    if (n != 5) { PyErr_SetString(PyExc_TypeError, "lerp(f0, f1, alpha, out, threads)"); return NULL; }
    Py_buffer b[3];
    const int flags[3] = {PyBUF_C_CONTIGUOUS | PyBUF_FORMAT, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT,
                          PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE};
    const int idx[3] = {0, 1, 3};
    int got = 0;
    double a;
    long long threads;
    PyObject *res = NULL;
    for (; got < 3; got++)
        if (PyObject_GetBuffer(args[idx[got]], &b[got], flags[got]) < 0) goto done;
    if (arg_float(args[2], &a) < 0 || arg_int(args[4], &threads) < 0) goto done;
    for (int i = 0; i < 3; i++)
        if (b[i].itemsize != 4 || fmt_kind(&b[i]) != 'f' || b[i].len != b[2].len) {
            PyErr_SetString(PyExc_ValueError, "lerp: three float32 arrays of one size");
            goto done;
        }
    lerp_threaded(b[0].buf, b[1].buf, (float)a, b[2].buf, b[2].len / 4, clamp_threads(threads));
    res = Py_None;
    Py_INCREF(res);
done:
    if (!res && PyErr_ExceptionMatches(PyExc_BufferError)) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "lerp: needs C-contiguous arrays (out writable)");
    }
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    return res;
}

/* frame_lerp(frames, i0, i1, alpha, out, threads): out = (frames[i1] - frames[i0]) * alpha + frames[i0]
 * for (F, ...) float32 frames and an out of one frame's size: the whole call checked and run in C. */
static PyObject *frame_lerp(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    if (n != 6) { PyErr_SetString(PyExc_TypeError, "frame_lerp(frames, i0, i1, alpha, out, threads)"); return NULL; }
    Py_buffer fb, ob;
    long long i0, i1, threads;
    double a;
    if (arg_int(args[1], &i0) < 0 || arg_int(args[2], &i1) < 0 || arg_float(args[3], &a) < 0 || arg_int(args[5], &threads) < 0)
        return NULL;
    if (PyObject_GetBuffer(args[0], &fb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "frame_lerp: frames must be C-contiguous");
        return NULL;
    }
    if (PyObject_GetBuffer(args[4], &ob, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
        PyErr_Clear();
        PyBuffer_Release(&fb);
        PyErr_SetString(PyExc_ValueError, "frame_lerp: out must be C-contiguous and writable");
        return NULL;
    }
    PyObject *res = NULL;
    const Py_ssize_t per = ob.len / 4, count = per ? fb.len / 4 / per : 0;
    if (fb.itemsize != 4 || ob.itemsize != 4 || fmt_kind(&fb) != 'f' || fmt_kind(&ob) != 'f' || per == 0 ||
        count * per * 4 != fb.len) {
        PyErr_SetString(PyExc_ValueError, "frame_lerp: float32 (F, ...) frames and an out of one frame");
    } else if (i0 < 0 || i1 < 0 || i0 >= count || i1 >= count) {
        PyErr_Format(PyExc_IndexError, "frame_lerp: frames %lld, %lld of %zd", i0, i1, count);
    } else {
        lerp_threaded((const float *)fb.buf + i0 * per, (const float *)fb.buf + i1 * per, (float)a, ob.buf, per,
                      clamp_threads(threads));
        res = Py_None;
        Py_INCREF(res);
    }
    PyBuffer_Release(&fb);
    PyBuffer_Release(&ob);
    return res;
}

/* ------------------------------------------------------------------ Quake 3 tag rotations */

/* Cofactor matrix of r (row i is r[i+1] x r[i+2], indices mod 3) and det = r[0] . cof[0], as
 * animkit.io.quake.tags._cofactors / _det compute them (same operations, same order). */
static inline double tag_cofactors(const double r[3][3], double c[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            c[i][j] = r[i1][j1] * r[i2][j2] - r[i1][j2] * r[i2][j1];
        }
    return r[0][0] * c[0][0] + r[0][1] * c[0][1] + r[0][2] * c[0][2];
}

/* One tag: axis rows a (3x3, row-major) -> the xyzw quaternion of the nearest rotation of the matrix whose
 * columns are the rows (tags.nearest_rotations then transforms.matrix3_to_quat).  Newton's polar iteration
 * R <- (R + R^-T) / 2 (R^-T as the cofactors times 1 / det), at most 30 steps, done after a step of at most
 * tags.NEWTON_DONE in every entry: the iteration then stands within 1e-15 of the polar factor (see there).
 * Returns 0, or 1 when the matrix must take the SVD instead (no convergence, singular, a mirror, or not finite). */
#define TAG_NEWTON_DONE 1.49e-8

/* a > b ? a : b: fmax where a is NaN (b is never), inlined (fmax itself is a library call here). */
static inline double tag_larger(double a, double b) { return a > b ? a : b; }
static int tag_quat(const double *a, double *q) {
    double r[3][3], c[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r[i][j] = a[3 * j + i];
    const double det0 = tag_cofactors(r, c);
    int done = 0;
    for (int it = 0; it < 30 && !done; it++) {
        const double inv = 1.0 / (it ? tag_cofactors(r, c) : det0);  /* the first step's cofactors are det0's */
        double most = 0.0, sum = 0.0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                const double step = 0.5 * (c[i][j] * inv - r[i][j]);
                r[i][j] += step;
                sum += step;  /* NaN when a step is */
                most = tag_larger(fabs(step), most);
            }
        done = sum == sum && most <= TAG_NEWTON_DONE;
    }
    int finite = 1;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) finite &= isfinite(r[i][j]) != 0;
    if (!(done && det0 > 0 && finite)) return 1;
    /* Shepperd's method as matrix3_to_quat: the largest of trace, m00, m11, m22 (the first on ties) */
    const double m00 = r[0][0], m11 = r[1][1], m22 = r[2][2], tr = m00 + m11 + m22;
    const double cand[4] = {tr, m00, m11, m22};
    int k = 0;
    for (int i = 1; i < 4; i++)
        if (cand[i] > cand[k]) k = i;
    double s, x, y, z, w;
    if (k == 0) {
        s = sqrt(tag_larger(1.0 + tr, 1e-300)) * 2;
        x = (r[2][1] - r[1][2]) / s, y = (r[0][2] - r[2][0]) / s, z = (r[1][0] - r[0][1]) / s, w = 0.25 * s;
    } else if (k == 1) {
        s = sqrt(tag_larger(1.0 + m00 - m11 - m22, 1e-300)) * 2;
        x = 0.25 * s, y = (r[0][1] + r[1][0]) / s, z = (r[0][2] + r[2][0]) / s, w = (r[2][1] - r[1][2]) / s;
    } else if (k == 2) {
        s = sqrt(tag_larger(1.0 + m11 - m00 - m22, 1e-300)) * 2;
        x = (r[0][1] + r[1][0]) / s, y = 0.25 * s, z = (r[1][2] + r[2][1]) / s, w = (r[0][2] - r[2][0]) / s;
    } else {
        s = sqrt(tag_larger(1.0 + m22 - m00 - m11, 1e-300)) * 2;
        x = (r[0][2] + r[2][0]) / s, y = (r[1][2] + r[2][1]) / s, z = 0.25 * s, w = (r[1][0] - r[0][1]) / s;
    }
    const double n = sqrt(x * x + y * y + z * z + w * w);
    if (n > 1e-300) {
        x /= n, y /= n, z /= n, w /= n;
    } else {
        x = y = z = 0.0, w = 1.0;
    }
    if (w < 0) x = -x, y = -y, z = -z, w = -w;
    q[0] = x, q[1] = y, q[2] = z, q[3] = w;
    return 0;
}

/* tag_quats(axes, out, redo): axes (N, 3, 3) float64 tag axis rows, out (N, 4) float64 quaternions,
 * redo (N,) uint8 set to 1 where the caller must use the SVD (out is then untouched); returns their count. */
static PyObject *tag_quats(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    if (n != 3) { PyErr_SetString(PyExc_TypeError, "tag_quats(axes, out, redo)"); return NULL; }
    Py_buffer b[3];
    const int flags[3] = {PyBUF_C_CONTIGUOUS | PyBUF_FORMAT, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE,
                          PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE};
    int got = 0;
    PyObject *res = NULL;
    for (; got < 3; got++)
        if (PyObject_GetBuffer(args[got], &b[got], flags[got]) < 0) goto done;
    const Py_ssize_t count = b[2].len;
    if (b[0].itemsize != 8 || fmt_kind(&b[0]) != 'f' || b[1].itemsize != 8 || fmt_kind(&b[1]) != 'f' ||
        b[2].itemsize != 1 || b[0].len != count * 72 || b[1].len != count * 32) {
        PyErr_SetString(PyExc_ValueError, "tag_quats: float64 (N, 3, 3) axes, float64 (N, 4) out, uint8 (N,) redo");
        goto done;
    }
    Py_ssize_t redo = 0;
    const double *a = b[0].buf;
    double *q = b[1].buf;
    unsigned char *flag = b[2].buf;
    for (Py_ssize_t i = 0; i < count; i++) {
        flag[i] = (unsigned char)tag_quat(a + 9 * i, q + 4 * i);
        redo += flag[i];
    }
    res = PyLong_FromSsize_t(redo);
done:
    if (!res && PyErr_ExceptionMatches(PyExc_BufferError)) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "tag_quats: needs C-contiguous arrays (out and redo writable)");
    }
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    return res;
}

/* Hemisphere continuity of tags.tag_rotations on one run of keys: the sign flips with each negative dot product of
 * neighbouring quaternions as computed (unflipped; summed left to right as np.sum does). */
static double tag_dot(const double *p, const double *q) {
    return ((p[0] * q[0] + p[1] * q[1]) + p[2] * q[2]) + p[3] * q[3];
}

/* Take the buffers of a tag kernel: each C-contiguous with items of ``size`` bytes (kind 'f' or 'i') and ``len``
 * bytes (len < 0: any); outputs writable.  Returns 0, or -1 with ValueError set (the taken ones stay in *got). */
static int tag_buffers(PyObject *const *args, Py_buffer *b, const char *kinds, const Py_ssize_t *sizes,
                       const Py_ssize_t *lens, int count, int first_out, int *got, const char *usage) {
    for (*got = 0; *got < count; (*got)++) {
        const int i = *got, flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (i >= first_out ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(args[i], &b[i], flags) < 0) {
            if (PyErr_ExceptionMatches(PyExc_MemoryError)) return -1; /* out of memory, not a wrong argument */
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s: argument %d needs a C-contiguous%s array", usage, i,
                         i >= first_out ? " writable" : "");
            return -1;
        }
        if (b[i].itemsize != sizes[i] || fmt_kind(&b[i]) != kinds[i] || (lens[i] >= 0 && b[i].len != lens[i])) {
            (*got)++;
            PyErr_Format(PyExc_ValueError, "%s: argument %d has the wrong item type or size", usage, i);
            return -1;
        }
    }
    return 0;
}

/* Whether tag_quat surely takes the axis rows a (3x3, row-major) without the SVD, and *delta >= ||a a^T - I||_F: true
 * when the rows are finite, det(a) > 0 and delta <= 1e-3.  Then the singular values s of a lie within 1e-3 of 1
 * (|s - 1| <= |s^2 - 1| <= delta), a is no mirror, and Newton's steps (s -> (s + 1/s) / 2: an error e becomes
 * e^2 / (2 (1 + e))) stop after three, far inside tag_quat's 30: it returns 0.  NaN anywhere gives false. */
static int tag_near(const double *a, double *delta) {
    const double *r0 = a, *r1 = a + 3, *r2 = a + 6;
    const double g00 = r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2] - 1.0;
    const double g11 = r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2] - 1.0;
    const double g22 = r2[0] * r2[0] + r2[1] * r2[1] + r2[2] * r2[2] - 1.0;
    const double g01 = r0[0] * r1[0] + r0[1] * r1[1] + r0[2] * r1[2];
    const double g02 = r0[0] * r2[0] + r0[1] * r2[1] + r0[2] * r2[2];
    const double g12 = r1[0] * r2[0] + r1[1] * r2[1] + r1[2] * r2[2];
    const double det = r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0]) +
                       r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
    *delta = sqrt(g00 * g00 + g11 * g11 + g22 * g22 + 2.0 * (g01 * g01 + g02 * g02 + g12 * g12));
    return det > 0 && *delta <= 1e-3;
}

#define TAG_DEG (180.0 / 3.141592653589793238462643383279502884)

/* The keys of one frame step from its two tag_near frames a, b (deltas da, db) without their quaternions, where the
 * bounds decide them: returns max(least, ceil(turn / max_step)) as tag_steps computes it from the quaternions, or 0
 * where the bounds leave two counts possible.  cos_least: a cosine above which the turn surely gives least keys (from
 * tag_steps).  Bounds: with P, Q the nearest rotations, <a, b> - <P, Q> = <a - P, Q> + <P, b - Q> + <a - P, b - Q>
 * and ||a - P||_F <= da, ||Q||_F = sqrt(3), so cos(turn) = (<P, Q> - 1) / 2 lies within 1.5 (da + db + da db) of
 * (<a, b> - 1) / 2 (1e-12 more for this sum's rounding).  tag_quat's quaternions stand within about 1e-14 of P's and
 * Q's (1e-15 in the matrices), which moves the turn computed from them by under 2e-5 degrees (2 acos(d) for d
 * within 1e-14 of 1: the steepest place): the range is widened by 1e-4 degrees, and the division and ceil are
 * monotonic, so a count equal at both ends of the range is the one computed from the quaternions. */
static long long tag_step_bound(const double *a, const double *b, double da, double db, double max_step,
                                long long least, double cos_least) {
    double dot = 0.0;
    for (int i = 0; i < 9; i++) dot += a[i] * b[i];
    const double mid = 0.5 * (dot - 1.0), err = 1.5 * (da + db + da * db) + 1e-12;
    if (mid - err > cos_least) return least;
    const double hi = TAG_DEG * acos(tag_larger(mid - err, -1.0)) + 1e-4;
    const double lo = TAG_DEG * acos(-tag_larger(-(mid + err), -1.0)) - 1e-4;  /* fmin(mid + err, 1) */
    const double c_lo = ceil(lo / max_step), c_hi = ceil(hi / max_step);
    if (!(c_hi <= 1073741824.0) || c_lo != c_hi) return 0;
    return (long long)c_hi > least ? (long long)c_hi : least;
}

/* tag_steps(axes, frames, counts, substeps, max_step_deg): keys per frame step of every tag, as
 * tags.segment_substeps computes them.  axes (F, T, 3, 3) float64 tag axis rows; frames (K,) int64 model frames
 * of the clip's keys, each in [0, F); counts (T, K - 1) int64 out: max(substeps, ceil(turn / max_step_deg)) where
 * turn is the angle (degrees) between the hemisphere-continuous quaternions of neighbouring keys (max_step_deg
 * <= 0 or NaN: substeps).  Returns the keys of all tags, sum(counts) + T, or -1 where a rotation needs the SVD or
 * a count is out of range (over 2**30): the caller then takes the NumPy path.  A frame step between two frames that
 * tag_near takes gets its count from tag_step_bound where that decides it (most steps: no quaternion computed);
 * the quaternions of the others are computed as before, and so are those of every frame tag_near does not take
 * (where the SVD may be needed). */
static PyObject *tag_steps(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    const char *usage = "tag_steps(axes, frames, counts, substeps, max_step_deg)";
    if (n != 5) { PyErr_SetString(PyExc_TypeError, usage); return NULL; }
    const long long substeps = PyLong_AsLongLong(args[3]);
    const double max_step = PyFloat_AsDouble(args[4]);
    if (PyErr_Occurred()) return NULL;
    Py_buffer b[3];
    int got = 0;
    PyObject *res = NULL;
    const char kinds[3] = {'f', 'i', 'i'};
    const Py_ssize_t sizes[3] = {8, 8, 8}, lens[3] = {-1, -1, -1};
    if (tag_buffers(args, b, kinds, sizes, lens, 3, 2, &got, usage) < 0) goto done;
    const Py_ssize_t k = b[1].len / 8, segs = k - 1, nt = segs > 0 ? b[2].len / 8 / segs : 0;
    const Py_ssize_t nf = nt > 0 ? b[0].len / (72 * nt) : 0;
    if (k < 2 || nt < 1 || b[2].len != 8 * nt * segs || b[0].len != 72 * nt * nf) {
        PyErr_SetString(PyExc_ValueError, "tag_steps: axes (F, T, 3, 3), frames (K,) with K >= 2, counts (T, K - 1)");
        goto done;
    }
    const double *axes = b[0].buf;
    const long long *frames = b[1].buf;
    long long *counts = b[2].buf;
    for (Py_ssize_t i = 0; i < k; i++)
        if (frames[i] < 0 || frames[i] >= nf) {
            PyErr_SetString(PyExc_ValueError, "tag_steps: a frame index is outside the axes");
            goto done;
        }
    const long long least = substeps > 1 ? substeps : 1;
    /* a turn under least * max_step - 1e-4 degrees gives least keys: its cosine (2 when there is none, -2 when every
     * turn does: a computed turn is at most 180 degrees and a few ulps) */
    const double turn_least = (double)least * max_step - 1e-4;
    const double cos_least = turn_least >= 180.0 ? -2.0 : turn_least > 0 ? cos(turn_least / TAG_DEG) + 1e-12 : 2.0;
    long long total = nt;
    for (Py_ssize_t t = 0; t < nt && total >= 0; t++) {
        double prev[4] = {0.0, 0.0, 0.0, 1.0}, q[4] = {0.0, 0.0, 0.0, 1.0}, dprev = 0.0, d = 0.0;
        const double *aprev = NULL;
        int near_prev = 0, have_prev = 0;
        for (Py_ssize_t i = 0; i < k; i++) {
            const double *a = axes + 9 * (frames[i] * nt + t);
            long long c = least;
            if (max_step > 0) {
                const int near = tag_near(a, &d);
                int have = !near;
                if (have && tag_quat(a, q)) { total = -1; break; }
                if (i > 0) {
                    c = near && near_prev ? tag_step_bound(aprev, a, dprev, d, max_step, least, cos_least) : 0;
                    if (!c) {
                        if (!have_prev) tag_quat(aprev, prev);  /* tag_near frames: never the SVD */
                        if (!have) tag_quat(a, q), have = 1;
                        const double dd = -tag_larger(-tag_larger(fabs(tag_dot(q, prev)), 0.0), -1.0);  /* fmin(fmax(.., 0), 1) */
                        const double turn = (2.0 * acos(dd)) * TAG_DEG, need = ceil(turn / max_step);
                        if (!(need <= 1073741824.0)) { total = -1; break; }
                        c = (long long)need > least ? (long long)need : least;
                    }
                }
                memcpy(prev, q, sizeof prev);
                aprev = a, dprev = d, near_prev = near, have_prev = have;
            }
            if (i > 0) {
                counts[t * segs + i - 1] = c;
                if (c > 1073741824LL || (total += c) > 1073741824LL) { total = -1; break; }
            }
        }
    }
    res = PyLong_FromLongLong(total);
done:
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    return res;
}

/* One key of tag_fill: the origin and axes of frames a, b lerped at frac and the rows normalised (tags.q3_lerp_tag,
 * the same operations in the same order), or frame a as stored (raw != 0: the clip's last key). */
static void tag_key(const double *oa, const double *ob, const double *xa, const double *xb, double frac, int raw,
                    double origin[3], double axes[9]) {
    if (raw) {
        memcpy(origin, oa, 3 * sizeof(double));
        memcpy(axes, xa, 9 * sizeof(double));
        return;
    }
    const double g = 1.0 - frac;
    for (int i = 0; i < 3; i++) origin[i] = g * oa[i] + frac * ob[i];
    for (int i = 0; i < 9; i++) axes[i] = g * xa[i] + frac * xb[i];
    for (int r = 0; r < 3; r++) {
        double *row = axes + 3 * r;
        const double norm = sqrt((row[0] * row[0] + row[1] * row[1]) + row[2] * row[2]);
        if (norm > 0)
            for (int i = 0; i < 3; i++) row[i] /= norm;
    }
}

/* tag_fill(origins, axes, frames, times, counts, out_times, out_origins, out_quats): the keys of tags.tag_samplers
 * (LINEAR) for every tag, tag after tag: per frame step k, counts[t, k] keys at fractions j / counts[t, k] lerped
 * as Quake 3's R_LerpTag does, then the last frame as stored; quaternions as tags.tag_rotations gives them
 * (nearest rotation, hemisphere-continuous per tag).  origins (F, T, 3) and axes (F, T, 3, 3) float64, frames (K,)
 * int64, times (K,) float64 seconds, counts (T, K - 1) int64 from tag_steps; out_times (N,) float64, out_origins
 * (N, 3) and out_quats (N, 4) float32 with N = sum(counts) + T.  Returns 0, or -1 where a rotation needs the SVD
 * (the caller then takes the NumPy path). */
static PyObject *tag_fill(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    const char *usage = "tag_fill(origins, axes, frames, times, counts, out_times, out_origins, out_quats)";
    if (n != 8) { PyErr_SetString(PyExc_TypeError, usage); return NULL; }
    Py_buffer b[8];
    int got = 0;
    PyObject *res = NULL;
    const char kinds[8] = {'f', 'f', 'i', 'f', 'i', 'f', 'f', 'f'};
    const Py_ssize_t sizes[8] = {8, 8, 8, 8, 8, 8, 4, 4}, lens[8] = {-1, -1, -1, -1, -1, -1, -1, -1};
    if (tag_buffers(args, b, kinds, sizes, lens, 8, 5, &got, usage) < 0) goto done;
    const Py_ssize_t k = b[2].len / 8, segs = k - 1, nt = segs > 0 ? b[4].len / 8 / segs : 0;
    const Py_ssize_t nf = nt > 0 ? b[1].len / (72 * nt) : 0, keys = b[5].len / 8;
    if (k < 2 || nt < 1 || b[4].len != 8 * nt * segs || b[1].len != 72 * nt * nf || b[0].len != 24 * nt * nf ||
        b[3].len != 8 * k || b[6].len != 12 * keys || b[7].len != 16 * keys) {
        PyErr_SetString(PyExc_ValueError, "tag_fill: origins (F, T, 3), axes (F, T, 3, 3), frames and times (K,) with "
                                          "K >= 2, counts (T, K - 1), out_times (N,), out_origins (N, 3), out_quats (N, 4)");
        goto done;
    }
    const double *origins = b[0].buf, *axes = b[1].buf, *times = b[3].buf;
    const long long *frames = b[2].buf, *counts = b[4].buf;
    double *out_t = b[5].buf;
    float *out_o = b[6].buf, *out_q = b[7].buf;
    long long need = nt;
    for (Py_ssize_t i = 0; i < nt * segs; i++) {
        if (counts[i] < 1 || counts[i] > keys) { need = -1; break; }
        need += counts[i];
    }
    for (Py_ssize_t i = 0; i < k && need >= 0; i++)
        if (frames[i] < 0 || frames[i] >= nf) need = -1;
    if (need != keys) {
        PyErr_SetString(PyExc_ValueError, "tag_fill: counts, frames and the outputs do not agree (use tag_steps)");
        goto done;
    }
    int redo = 0;
    Py_ssize_t at = 0;
    for (Py_ssize_t t = 0; t < nt && !redo; t++) {
        double prev[4] = {0.0, 0.0, 0.0, 1.0}, q[4], origin[3], x[9], sign = 1.0;
        for (Py_ssize_t s = 0; s <= segs && !redo; s++) {
            const long long c = s < segs ? counts[t * segs + s] : 1;
            const Py_ssize_t fa = frames[s], fb = frames[s < segs ? s + 1 : s];
            for (long long j = 0; j < c; j++, at++) {
                const double frac = s < segs ? (double)j / (double)c : 0.0;
                tag_key(origins + 3 * (fa * nt + t), origins + 3 * (fb * nt + t), axes + 9 * (fa * nt + t),
                        axes + 9 * (fb * nt + t), frac, s == segs, origin, x);
                out_t[at] = s < segs ? times[s] + frac * (times[s + 1] - times[s]) : times[s];
                if (tag_quat(x, q)) { redo = 1; break; }
                if ((s > 0 || j > 0) && tag_dot(q, prev) < 0) sign = -sign;
                memcpy(prev, q, sizeof prev);
                for (int i = 0; i < 3; i++) out_o[3 * at + i] = (float)origin[i];
                for (int i = 0; i < 4; i++) out_q[4 * at + i] = (float)(q[i] * sign);
            }
        }
    }
    res = PyLong_FromLong(redo ? -1 : 0);
done:
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    return res;
}

/* ------------------------------------------------------------------ MD3 records */

/* The packed records of argument 0 as a C-contiguous buffer of any format; ValueError naming ``usage`` for an object
 * that is not one (a MemoryError stays what it is).  Returns 0, or -1 with the exception set. */
static int record_bytes(PyObject *o, Py_buffer *v, const char *usage) {
    if (PyObject_GetBuffer(o, v, PyBUF_C_CONTIGUOUS) == 0) return 0;
    if (PyErr_ExceptionMatches(PyExc_BufferError) || PyErr_ExceptionMatches(PyExc_TypeError)) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: argument 0 needs a C-contiguous buffer", usage);
    }
    return -1;
}

/* tag_records(tags, origins, axes): the float32 origins and axis rows of N packed MD3 tags (md3Tag_t: char[64] name,
 * float32 origin[3], float32 axis[3][3]; 112 bytes each, C-contiguous) into float64 origins (N, 3) and axes (N, 3, 3)
 * (C-contiguous, writable), as NumPy's astype(float64) of the two fields gives them.  Returns 1 when all are finite,
 * 0 when one is not, -1 on a big-endian host (the outputs untouched: the caller asks NumPy). */
static PyObject *tag_records(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    const char *usage = "tag_records(tags, origins, axes)";
    if (n != 3) { PyErr_SetString(PyExc_TypeError, usage); return NULL; }
    Py_buffer rec, b[2];
    int got = 0;
    PyObject *res = NULL;
    if (record_bytes(args[0], &rec, usage) < 0) return NULL;
    const char kinds[2] = {'f', 'f'};
    const Py_ssize_t sizes[2] = {8, 8}, lens[2] = {-1, -1};
    if (tag_buffers(args + 1, b, kinds, sizes, lens, 2, 0, &got, usage) < 0) goto done;
    const Py_ssize_t count = b[0].len / 24;
    if (b[0].len != 24 * count || b[1].len != 72 * count || rec.len != 112 * count) {
        PyErr_SetString(PyExc_ValueError, "tag_records: tags (N,) of 112 bytes, origins (N, 3), axes (N, 3, 3)");
        goto done;
    }
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    const unsigned char *d = rec.buf;
    double *origins = b[0].buf, *axes = b[1].buf;
    int ok = 1;
    for (Py_ssize_t i = 0; i < count; i++) {
        float f[12];
        memcpy(f, d + 112 * i + 64, sizeof f);
        for (int k = 0; k < 3; k++) origins[3 * i + k] = f[k];
        for (int k = 0; k < 9; k++) axes[9 * i + k] = f[3 + k];
        for (int k = 0; k < 12; k++) ok &= fabsf(f[k]) <= FLT_MAX;
    }
    res = PyLong_FromLong(ok);
#else
    res = PyLong_FromLong(-1);
#endif
done:
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    PyBuffer_Release(&rec);
    return res;
}

/* latin1_names(records, itemsize, offset, width): the char[width] field at ``offset`` of each ``itemsize``-byte
 * record of a C-contiguous buffer as a list of str, its trailing NULs dropped and decoded latin-1 (NumPy's
 * S<width> tolist(), then bytes.decode("latin-1") of each): one call for an MD3's frame or tag names. */
static PyObject *latin1_names(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    const char *usage = "latin1_names(records, itemsize, offset, width)";
    Py_ssize_t v[3] = {0, 0, 0};
    for (int i = 0; n == 4 && i < 3; i++)
        if ((v[i] = PyLong_AsSsize_t(args[i + 1])) == -1 && PyErr_Occurred()) return NULL;
    if (n != 4) { PyErr_SetString(PyExc_TypeError, usage); return NULL; }
    const Py_ssize_t size = v[0], offset = v[1], width = v[2];
    if (size < 1 || offset < 0 || width < 0 || offset > size || width > size - offset) {
        PyErr_Format(PyExc_ValueError, "%s: needs 0 <= offset, 0 <= width, offset + width <= itemsize", usage);
        return NULL;
    }
    Py_buffer rec;
    if (record_bytes(args[0], &rec, usage) < 0) return NULL;
    PyObject *res = NULL;
    if (rec.len % size != 0) {
        PyErr_Format(PyExc_ValueError, "%s: the buffer is not a whole number of records", usage);
        goto done;
    }
    const Py_ssize_t count = rec.len / size;
    res = PyList_New(count);
    for (Py_ssize_t i = 0; res && i < count; i++) {
        const char *s = (const char *)rec.buf + size * i + offset;
        Py_ssize_t len = width;
        while (len > 0 && s[len - 1] == 0) len--;
        PyObject *name = PyUnicode_DecodeLatin1(s, len, NULL);
        if (!name) Py_CLEAR(res);
        else PyList_SET_ITEM(res, i, name);
    }
done:
    PyBuffer_Release(&rec);
    return res;
}

/* md2_clip_bases(names): md2.clip_bases of a list of str -- each name without the frame number ending it, the
 * sequence digit of a number of exactly three digits not starting with 0 kept (clip_base) -- in one pass; None where
 * a name is not a str of ASCII characters from '!' to '~' (a character strip would cut, or any other the Python
 * passes are left to judge) or where its base would be empty (clip_base's fallbacks): then the caller's passes run. */
static PyObject *md2_clip_bases(PyObject *self, PyObject *names) {
    if (!PyList_Check(names)) {
        PyErr_SetString(PyExc_TypeError, "md2_clip_bases(names): names must be a list of str");
        return NULL;
    }
    const Py_ssize_t count = PyList_GET_SIZE(names);
    PyObject *res = PyList_New(count);
    if (!res) return NULL;
    for (Py_ssize_t i = 0; i < count; i++) {
        PyObject *name = PyList_GET_ITEM(names, i);
        if (!PyUnicode_CheckExact(name) || !PyUnicode_IS_ASCII(name)) goto decline;
        Py_ssize_t len = 0;
        const char *s = PyUnicode_AsUTF8AndSize(name, &len);  /* an ASCII str's own bytes: nothing allocated */
        if (!s) { Py_DECREF(res); return NULL; }
        for (Py_ssize_t k = 0; k < len; k++)
            if (s[k] < '!' || s[k] > '~') goto decline;
        Py_ssize_t cut = len;
        while (cut > 0 && s[cut - 1] >= '0' && s[cut - 1] <= '9') cut--;
        if (len - cut == 3 && s[cut] != '0') cut++;
        if (cut == 0) goto decline;
        PyObject *base = PyUnicode_Substring(name, 0, cut);
        if (!base) { Py_DECREF(res); return NULL; }
        PyList_SET_ITEM(res, i, base);
    }
    return res;
decline:
    Py_DECREF(res);  /* the items not yet set are NULL, which the list's deallocation skips */
    Py_RETURN_NONE;
}

/* md3_frame(xyz, normal, table, positions, normals): one frame of an MD3 surface decoded as md3.MD3Surface.positions
 * and normals give it.  xyz (V, 3) int16 and normal (V,) uint16, any strides (the fields of the packed vertex
 * records); table (65536, 3) float32, C-contiguous (normals.latlong_normals); out: positions (V, 3) float32 =
 * xyz * float32(1 / 64) (exact) and normals (V, 3) float32 = table[normal], both C-contiguous and writable.  Returns
 * True, or False on a big-endian host (the outputs untouched: the caller asks NumPy). */
static PyObject *md3_frame(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    const char *usage = "md3_frame(xyz, normal, table, positions, normals)";
    if (n != 5) { PyErr_SetString(PyExc_TypeError, usage); return NULL; }
    Py_buffer in[2], b[3];
    int took = 0, got = 0;
    PyObject *res = NULL;
    for (; took < 2; took++)
        if (PyObject_GetBuffer(args[took], &in[took], PyBUF_RECORDS_RO) < 0) {
            if (PyErr_ExceptionMatches(PyExc_MemoryError)) goto done;
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s: argument %d needs an array", usage, took);
            goto done;
        }
    const char kinds[3] = {'f', 'f', 'f'};
    const Py_ssize_t sizes[3] = {4, 4, 4}, lens[3] = {65536 * 12, -1, -1};
    if (tag_buffers(args + 2, b, kinds, sizes, lens, 3, 1, &got, usage) < 0) goto done;
    const Py_buffer *xyz = &in[0], *nrm = &in[1];
    const Py_ssize_t nv = xyz->ndim == 2 ? xyz->shape[0] : -1;
    if (nv < 0 || xyz->shape[1] != 3 || xyz->itemsize != 2 || fmt_kind(xyz) != 'i' || nrm->ndim != 1 ||
        nrm->shape[0] != nv || nrm->itemsize != 2 || fmt_kind(nrm) != 'u' || b[1].len != 12 * nv || b[2].len != 12 * nv) {
        PyErr_SetString(PyExc_ValueError, "md3_frame: xyz (V, 3) int16, normal (V,) uint16, table (65536, 3) float32, "
                                          "positions and normals (V, 3) float32");
        goto done;
    }
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    const char *xp = xyz->buf, *np_ = nrm->buf;
    const float *table = b[0].buf;
    float *pos = b[1].buf, *out = b[2].buf;
    for (Py_ssize_t v = 0; v < nv; v++) {
        for (int k = 0; k < 3; k++) {
            int16_t x;
            memcpy(&x, xp + v * xyz->strides[0] + k * xyz->strides[1], 2);
            pos[3 * v + k] = (float)x * 0.015625f;
        }
        uint16_t code;
        memcpy(&code, np_ + v * nrm->strides[0], 2);
        memcpy(out + 3 * v, table + 3 * (size_t)code, 12);
    }
    res = Py_NewRef(Py_True);
#else
    res = Py_NewRef(Py_False);
#endif
done:
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    for (int i = 0; i < took; i++) PyBuffer_Release(&in[i]);
    return res;
}

/* ------------------------------------------------------------------ real paths */

/* realpath(path): bytes -> libc realpath(3) of it (symbolic links, '.', '..' and repeated slashes resolved, made
 * absolute) as bytes, or None where libc gives nothing (a missing component, a loop, a NUL inside, no realpath on
 * this system): the caller then asks os.path.realpath.  One C call instead of Python's walk (an lstat per
 * component), e.g. tree_root's per load. */
static PyObject *real_path(PyObject *self, PyObject *arg) {
    if (!PyBytes_Check(arg)) {
        PyErr_SetString(PyExc_TypeError, "realpath(path: bytes)");
        return NULL;
    }
#ifdef _WIN32
    Py_RETURN_NONE;
#else
    const char *path = PyBytes_AS_STRING(arg);
    if ((Py_ssize_t)strlen(path) != PyBytes_GET_SIZE(arg)) Py_RETURN_NONE;
    char *out;
    Py_BEGIN_ALLOW_THREADS
    out = realpath(path, NULL);
    Py_END_ALLOW_THREADS
    if (out == NULL) Py_RETURN_NONE;
    PyObject *res = PyBytes_FromString(out);
    free(out);
    return res;
#endif
}

/* ------------------------------------------------------------------ finite check */

/* all_finite(arrays): 1 when no float32 / float64 item of the C-contiguous arrays is NaN or infinite (integer and
 * bool arrays hold none), 0 when one is; -1 when an array is something else (another float width, not contiguous,
 * not a buffer): the caller then asks NumPy.  One call over a scene's many small arrays (validate.all_finite). */
typedef int (*array_check)(const Py_buffer *v, const void *ctx);
static PyObject *every_array(PyObject *arrays, const char *what, array_check check, const void *ctx);

/* 1 when none of the m floats is NaN or infinite, else 0. */
static int floats_finite(const float *f, Py_ssize_t m) {
    for (Py_ssize_t k = 0; k < m; k++)
        if (!isfinite(f[k])) return 0;
    return 1;
}

static int finite_check(const Py_buffer *v, const void *ctx) {
    (void)ctx;
    const char kind = fmt_kind(v);
    /* blocks of 256 items without an exit inside (a loop the compiler vectorises): |x| <= max is false for NaN */
    if (kind == 'f' && v->itemsize == 4) {
        const float *f = v->buf;
        const Py_ssize_t m = v->len / 4;
        for (Py_ssize_t k = 0; k < m; k += 256) {
            const Py_ssize_t stop = m - k < 256 ? m : k + 256;
            int ok = 1;
            for (Py_ssize_t j = k; j < stop; j++) ok &= fabsf(f[j]) <= FLT_MAX;
            if (!ok) return 0;
        }
        return 1;
    }
    if (kind == 'f' && v->itemsize == 8) {
        const double *d = v->buf;
        const Py_ssize_t m = v->len / 8;
        for (Py_ssize_t k = 0; k < m; k += 256) {
            const Py_ssize_t stop = m - k < 256 ? m : k + 256;
            int ok = 1;
            for (Py_ssize_t j = k; j < stop; j++) ok &= fabs(d[j]) <= DBL_MAX;
            if (!ok) return 0;
        }
        return 1;
    }
    return (kind == 'i' || kind == 'u') ? 1 : -1;
}

static PyObject *all_finite(PyObject *self, PyObject *arrays) {
    return every_array(arrays, "all_finite: a sequence of arrays", finite_check, NULL);
}

static PyObject *openmp(PyObject *self, PyObject *unused) {
#ifdef _OPENMP
    return PyLong_FromLong(omp_get_max_threads());
#else
    return PyLong_FromLong(0);
#endif
}

static PyObject *unit_rows(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *increasing(PyObject *self, PyObject *arrays);
static PyObject *gltf_runs(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *gltf_tracks(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *gltf_gather(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *one_hot_rows(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *instances(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *owners_finite(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *weights_ok(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *gltf_key_tracks(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *gltf_nodes(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *gltf_primitive(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *smooth_normals(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *tds_tri(PyObject *self, PyObject *const *args, Py_ssize_t n);
static PyObject *tds_chunks(PyObject *self, PyObject *const *args, Py_ssize_t n);

static PyMethodDef module_methods[] = {
    {"pose_job", pose_job, METH_VARARGS, "Bind a packed clip and its outputs (see animkit.anim.kernels.pack_clip)."},
    {"skin_job", skin_job, METH_VARARGS, "Bind a skinned mesh, its palette and its outputs."},
    {"morph_job", morph_job, METH_VARARGS, "Bind a morph base, its targets and an output."},
    {"rigid_job", rigid_job, METH_VARARGS, "Bind a rigid mesh to one node's world matrix."},
    {"frames_job", frames_job, METH_VARARGS, "Bind a one-hot weights channel (vertex animation) and its mesh."},
    {"lerp", (PyCFunction)(void (*)(void))lerp, METH_FASTCALL, "out = (f1 - f0) * alpha + f0 (float32)."},
    {"frame_lerp", (PyCFunction)(void (*)(void))frame_lerp, METH_FASTCALL, "out = lerp of frames[i0], frames[i1]."},
    {"tag_quats", (PyCFunction)(void (*)(void))tag_quats, METH_FASTCALL, "Quake 3 tag axes -> nearest-rotation quaternions."},
    {"tag_steps", (PyCFunction)(void (*)(void))tag_steps, METH_FASTCALL, "Quake 3 tag keys per frame step."},
    {"tag_fill", (PyCFunction)(void (*)(void))tag_fill, METH_FASTCALL, "Quake 3 tag keys: times, origins, quaternions."},
    {"tag_records", (PyCFunction)(void (*)(void))tag_records, METH_FASTCALL, "MD3 tag records -> float64 origins and axes; 1 when finite."},
    {"md3_frame", (PyCFunction)(void (*)(void))md3_frame, METH_FASTCALL, "One frame of an MD3 surface: float32 positions and normals."},
    {"md2_clip_bases", md2_clip_bases, METH_O, "md2.clip_bases of a list of str in one pass, or None: ask the Python passes."},
    {"latin1_names", (PyCFunction)(void (*)(void))latin1_names, METH_FASTCALL, "Fixed-width NUL-padded names of packed records as str."},
    {"realpath", real_path, METH_O, "libc realpath(3) of a bytes path, or None (then ask os.path.realpath)."},
    {"all_finite", all_finite, METH_O, "1 when no float item of the arrays is NaN or infinite, 0 if one is, -1: ask NumPy."},
    {"openmp_threads", openmp, METH_NOARGS, "OpenMP's thread count, 0 when built without OpenMP."},
    {"unit_rows", (PyCFunction)(void (*)(void))unit_rows, METH_FASTCALL, "1 when every (K, 4) float32 row's squared length is in [lo, hi], 0 if not, -1: ask NumPy."},
    {"increasing", increasing, METH_O, "1 when every 1-D float64 array strictly increases, 0 if one does not, -1: ask NumPy."},
    {"gltf_runs", (PyCFunction)(void (*)(void))gltf_runs, METH_FASTCALL, "Where plain glTF accessors lie (int64 rows), or None: ask accessors.plain_runs."},
    {"gltf_tracks", (PyCFunction)(void (*)(void))gltf_tracks, METH_FASTCALL, "The plain channels of a glTF animation (int64 rows), or None: ask reader.plain_tracks."},
    {"gltf_gather", (PyCFunction)(void (*)(void))gltf_gather, METH_FASTCALL, "The runs of gltf_runs rows in one buffer, one after another (a bytearray)."},
    {"one_hot_rows", (PyCFunction)(void (*)(void))one_hot_rows, METH_FASTCALL, "The frame of each key of a one-hot float32 weights output (int32 bytearray), or None."},
    {"instances", (PyCFunction)(void (*)(void))instances, METH_FASTCALL, "Objects of a class made without __init__, their __dict__ a template and columns."},
    {"owners_finite", (PyCFunction)(void (*)(void))owners_finite, METH_FASTCALL, "1 when the memory owners of the arrays are all finite, -1: ask validate.finite_arrays."},
    {"weights_ok", (PyCFunction)(void (*)(void))weights_ok, METH_FASTCALL, "1 when (V, K) float32 skin weights are >= 0 and sum to 1 within tol, 0 if not, -1: ask NumPy."},
    {"gltf_nodes", (PyCFunction)(void (*)(void))gltf_nodes, METH_FASTCALL, "A glTF document's plain nodes and those naming a mesh, or None: ask reader.Reader.nodes."},
    {"gltf_primitive", (PyCFunction)(void (*)(void))gltf_primitive, METH_FASTCALL, "A glTF primitive's plain Scene mesh (its morph targets not read), or None: ask reader.Reader.primitive."},
    {"gltf_key_tracks", (PyCFunction)(void (*)(void))gltf_key_tracks, METH_FASTCALL, "A glTF animation's STEP / LINEAR TRS samplers and channels, or None: ask reader.plain_animation."},
    {"smooth_normals", (PyCFunction)(void (*)(void))smooth_normals, METH_FASTCALL, "Smoothing-group corner normals and the vertex split of ops.normals.compute_normals, or -1: ask NumPy."},
    {"tds_tri", (PyCFunction)(void (*)(void))tds_tri, METH_FASTCALL, "The sub-chunks of a 3DS triangle object as offsets and counts, or None: ask editor.read_tri_object."},
    {"tds_chunks", (PyCFunction)(void (*)(void))tds_chunks, METH_FASTCALL, "The 3DS chunks laid end to end in a byte range (chunks.Chunk items), or None: ask chunks.children's generator."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "animkit._native", "Compiled kernels of animkit's runtime (see animkit.anim.kernels).", -1,
    module_methods,
};

PyMODINIT_FUNC PyInit__native(void) {
    if (PyType_Ready(&JobType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&JobType);
    if (PyModule_AddObject(m, "Job", (PyObject *)&JobType) < 0) {
        Py_DECREF(&JobType);
        Py_DECREF(m);
        return NULL;
    }
    PyModule_AddIntConstant(m, "ABI", 1);
    return m;
}

/* ------------------------------------------------------------------ key checks (validate.surely_unit / strictly_increasing) */

/* The verdict of check over a sequence of arrays: 1 when every C-contiguous buffer passes (check gives 1), 0 at
 * the first that fails (0), -1 at the first it declines (-1) or that is not such a buffer. */
static PyObject *every_array(PyObject *arrays, const char *what, array_check check, const void *ctx) {
    PyObject *seq = PySequence_Fast(arrays, what);
    if (!seq) return NULL;
    const Py_ssize_t m = PySequence_Fast_GET_SIZE(seq);
    PyObject **items = PySequence_Fast_ITEMS(seq);
    long verdict = 1;
    for (Py_ssize_t i = 0; i < m && verdict == 1; i++) {
        Py_buffer v;
        if (PyObject_GetBuffer(items[i], &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND) < 0) {
            PyErr_Clear();
            verdict = -1;
            break;
        }
        verdict = check(&v, ctx);
        PyBuffer_Release(&v);
    }
    Py_DECREF(seq);
    return PyLong_FromLong(verdict);
}

/* 1 when each of the ``rows`` (x, y, z, w) float32 quaternions of q has a squared length in [lo, hi] (unit_check's
 * sums), else 0. */
static int quats_unit(const float *q, Py_ssize_t rows, float lo, float hi) {
    int ok = 1;
    for (Py_ssize_t k = 0; k < rows; k++) {
        const float *r = q + 4 * k;
        float s = r[0] * r[0];
        s += r[1] * r[1];
        s += r[2] * r[2];
        s += r[3] * r[3];
        ok &= (s >= lo) & (s <= hi);
    }
    return ok;
}

/* (K, 4) float32 rows whose squared length s = x*x + y*y + z*z + w*w (summed in that order, each step rounded to
 * float32, as validate._plainly_unit's NumPy computes it) lies in [bounds[0], bounds[1]]; NaN fails. */
static int unit_check(const Py_buffer *v, const void *ctx) {
    const float lo = ((const float *)ctx)[0], hi = ((const float *)ctx)[1];
    if (fmt_kind(v) != 'f' || v->itemsize != 4 || v->ndim != 2 || v->shape[1] != 4) return -1;
    return quats_unit(v->buf, v->shape[0], lo, hi);
}

/* unit_rows(arrays, lo, hi): unit_check over every array (the bounds as float32), -1 for another kind of array
 * (the caller then asks NumPy).  One call over every rotation track of a file (validate.surely_unit). */
static PyObject *unit_rows(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    double lo_d, hi_d;
    if (n != 3 || arg_float(args[1], &lo_d) < 0 || arg_float(args[2], &hi_d) < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "unit_rows(arrays, lo, hi)");
        return NULL;
    }
    const float bounds[2] = {(float)lo_d, (float)hi_d};
    return every_array(args[0], "unit_rows: a sequence of arrays", unit_check, bounds);
}

/* 1 when no t[k+1] - t[k] <= 0 among the ``count`` float64 times (NaN passes, as NumPy's comparison has it). */
static int times_increasing(const double *t, Py_ssize_t count) {
    int bad = 0;
    for (Py_ssize_t k = 1; k < count; k++) bad |= (t[k] - t[k - 1] <= 0);
    return !bad;
}

/* A 1-D float64 array with no t[k+1] - t[k] <= 0 (the difference as NumPy computes it: NaN passes, as there). */
static int increasing_check(const Py_buffer *v, const void *ctx) {
    (void)ctx;
    if (fmt_kind(v) != 'f' || v->itemsize != 8 || v->ndim != 1) return -1;
    return times_increasing(v->buf, v->shape[0]);
}

/* increasing(arrays): increasing_check over every array, -1 for another kind of array (the caller then asks
 * NumPy).  One call over every sampler's key times (validate.strictly_increasing). */
static PyObject *increasing(PyObject *self, PyObject *arrays) {
    return every_array(arrays, "increasing: a sequence of arrays", increasing_check, NULL);
}

/* ------------------------------------------------------------------ glTF accessor runs and animation tracks */

#define GLTF_BIG ((long long)1 << 40)

/* The JSON keys these look up, interned once (a lookup then costs a hash compare, not a new string). */
static PyObject *gltf_keys[17];
static const char *const gltf_key_names[17] = {"componentType", "type", "sparse", "normalized", "bufferView", "count", "byteOffset", "buffer", "byteLength", "byteStride", "target", "node", "path", "sampler", "interpolation", "input", "output"};
enum { K_COMPONENTTYPE, K_TYPE, K_SPARSE, K_NORMALIZED, K_BUFFERVIEW, K_COUNT, K_BYTEOFFSET, K_BUFFER, K_BYTELENGTH, K_BYTESTRIDE, K_TARGET, K_NODE, K_PATH, K_SAMPLER, K_INTERPOLATION, K_INPUT, K_OUTPUT };

static int gltf_init_keys(void) {
    if (gltf_keys[0] != NULL) return 1;
    for (int k = 0; k < 17; k++)
        if ((gltf_keys[k] = PyUnicode_InternFromString(gltf_key_names[k])) == NULL) return 0;
    return 1;
}

static PyObject *gltf_get(PyObject *d, int key) { return PyDict_GetItemWithError(d, gltf_keys[key]); }

/* Take the key objects of the dict d (a glTF JSON object) that equal one of the ``count`` keys (interned str
 * objects, or ones taken before; gltf_learn: gltf_keys) as the keys to look up with:
 * a JSON parser that gives every "count" of a document one str object (orjson does) then has each lookup find its
 * key by identity, not by comparing the characters.  The same str values, so every lookup finds what it found. */
static void gltf_learn_names(PyObject *d, PyObject **keys, int count) {
    Py_ssize_t pos = 0;
    PyObject *key, *value;
    if (d == NULL || !PyDict_CheckExact(d)) return;
    while (PyDict_Next(d, &pos, &key, &value)) {
        int k = 0;
        if (!PyUnicode_CheckExact(key)) continue;
        while (k < count && keys[k] != key) k++;
        if (k < count) continue;  /* already the one looked up with */
        const Py_hash_t hash = PyObject_Hash(key);  /* (cached in the str: an integer compare sorts out the rest) */
        for (k = 0; k < count; k++) {
            if (hash == -1 || PyObject_Hash(keys[k]) != hash) continue;
            const int cmp = PyUnicode_Compare(key, keys[k]);
            if (cmp == -1 && PyErr_Occurred()) {
                PyErr_Clear();
                return;
            }
            if (cmp == 0) {
                Py_INCREF(key);
                Py_SETREF(keys[k], key);
                break;
            }
        }
    }
}

static void gltf_learn(PyObject *d) { gltf_learn_names(d, gltf_keys, 17); }

static int gltf_int(PyObject *d, int key, long long dflt, int sign, long long *out);

/* gltf_learn of the JSON objects a read looks at first: ``first`` of ``items`` (a list) and, for an accessor, its
 * bufferView of ``views`` (else NULL), or, for a channel, its target. */
static void gltf_learn_first(PyObject *items, Py_ssize_t first, PyObject *views) {
    if (!PyList_Check(items) || first < 0 || first >= PyList_GET_SIZE(items)) return;
    PyObject *d = PyList_GET_ITEM(items, first);
    if (!PyDict_CheckExact(d)) return;
    gltf_learn(d);
    if (views != NULL) {
        long long v;
        if (gltf_int(d, K_BUFFERVIEW, -1, 0, &v) && v < PyList_GET_SIZE(views)) gltf_learn(PyList_GET_ITEM(views, v));
    } else {
        gltf_learn(gltf_get(d, K_TARGET));
    }
    PyErr_Clear();
}

/* The exact Python int d[key] (``dflt`` when absent and dflt >= 0) into *out, in [0, 2**40) (negative allowed when
 * ``sign``): 1, or 0 for anything else (absent without default, another type, out of that range). */
static int gltf_int(PyObject *d, int key, long long dflt, int sign, long long *out) {
    PyObject *v = gltf_get(d, key);
    if (v == NULL) {
        if (dflt < 0) return 0;
        *out = dflt;
        return 1;
    }
    if (!PyLong_CheckExact(v)) return 0;
    int overflow = 0;
    long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (overflow || (x == -1 && PyErr_Occurred())) {
        PyErr_Clear();
        return 0;
    }
    if (x >= GLTF_BIG || (!sign && x < 0) || x <= -GLTF_BIG) return 0;
    *out = x;
    return 1;
}

static int gltf_width(PyObject *type) {
    static const char *names[] = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
    static const int widths[] = {1, 2, 3, 4, 4, 9, 16};
    if (type == NULL || !PyUnicode_Check(type)) return 0;
    for (int k = 0; k < 7; k++)
        if (PyUnicode_CompareWithASCIIString(type, names[k]) == 0) return widths[k];
    return 0;
}

static int gltf_itemsize(long long component) {
    switch (component) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
    }
}

/* The plain run of accessor ``i`` by accessors.read_plain's rules (exact Python ints only, every number under
 * 2**40) into row: buffer, first byte, count, width, componentType.  1, or 0 when it is not plain or holds
 * anything this declines (an error set on the way is the caller's to clear). */
static int gltf_run(PyObject *accs, PyObject *views, PyObject *lens, long long i, long long *row) {
    long long component, view_index, count, offset, buffer, start, length, buflen, stride;
    int overflow = 0;
    if (i < 0 || i >= PyList_GET_SIZE(accs)) return 0;
    PyObject *acc = PyList_GET_ITEM(accs, i);
    if (!PyDict_CheckExact(acc)) return 0;
    if (!gltf_int(acc, K_COMPONENTTYPE, -1, 1, &component)) return 0;
    const int size = gltf_itemsize(component), width = gltf_width(gltf_get(acc, K_TYPE));
    if (!size || !width || gltf_get(acc, K_SPARSE) != NULL) return 0;
    PyObject *norm = gltf_get(acc, K_NORMALIZED);
    if (norm != NULL && norm != Py_None && norm != Py_False) return 0;
    if (!gltf_int(acc, K_BUFFERVIEW, -1, 0, &view_index) || !gltf_int(acc, K_COUNT, -1, 0, &count)
        || !gltf_int(acc, K_BYTEOFFSET, 0, 0, &offset) || count <= 0 || view_index >= PyList_GET_SIZE(views))
        return 0;
    PyObject *view = PyList_GET_ITEM(views, view_index);
    if (!PyDict_CheckExact(view) || !gltf_int(view, K_BUFFER, -1, 0, &buffer) || !gltf_int(view, K_BYTEOFFSET, 0, 0, &start)
        || !gltf_int(view, K_BYTELENGTH, -1, 0, &length) || buffer >= PyList_GET_SIZE(lens))
        return 0;
    PyObject *bl = PyList_GET_ITEM(lens, buffer);
    if (!PyLong_CheckExact(bl)) return 0;
    buflen = PyLong_AsLongLongAndOverflow(bl, &overflow);
    if (overflow || buflen < 0) return 0;
    const long long elem = (long long)size * width;
    PyObject *so = gltf_get(view, K_BYTESTRIDE);
    if (so != NULL && so != Py_None) {
        if (!gltf_int(view, K_BYTESTRIDE, -1, 0, &stride) || stride != elem) return 0;
    }
    if (offset + elem * count > length || start + length > buflen || (start + offset) % size) return 0;
    row[0] = buffer;
    row[1] = start + offset;
    row[2] = count;
    row[3] = width;
    row[4] = component;
    return 1;
}

/* gltf_runs(accessors, views, buffer_lengths, indices): where each accessor of ``indices`` lies, as bytes of
 * int64 rows (gltf_run's), when every one is plain; None when one is not, or is anything this declines (a float
 * count, a huge offset ...): the caller then asks the Python reference, accessors.plain_runs, which decides. */
static PyObject *gltf_runs(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    if (n != 4 || !PyList_Check(args[0]) || !PyList_Check(args[1]) || !PyList_Check(args[2]) || !PyList_Check(args[3])) {
        PyErr_SetString(PyExc_TypeError, "gltf_runs(accessors: list, views: list, buffer_lengths: list, indices: list)");
        return NULL;
    }
    if (!gltf_init_keys()) return NULL;
    PyObject *idx = args[3];
    const Py_ssize_t m = PyList_GET_SIZE(idx);
    if (m && PyLong_CheckExact(PyList_GET_ITEM(idx, 0))) {
        const Py_ssize_t first = PyLong_AsSsize_t(PyList_GET_ITEM(idx, 0));
        if (first == -1) PyErr_Clear();
        gltf_learn_first(args[0], first, args[1]);
    }
    PyObject *out = PyBytes_FromStringAndSize(NULL, m * 5 * (Py_ssize_t)sizeof(long long));
    if (!out) return NULL;
    long long *row = (long long *)PyBytes_AS_STRING(out);
    for (Py_ssize_t k = 0; k < m; k++, row += 5) {
        PyObject *io = PyList_GET_ITEM(idx, k);
        int overflow = 0;
        if (!PyLong_CheckExact(io)) goto decline;
        const long long i = PyLong_AsLongLongAndOverflow(io, &overflow);
        if (overflow || !gltf_run(args[0], args[1], args[2], i, row)) goto decline;
    }
    return out;
decline:
    PyErr_Clear();
    Py_DECREF(out);
    Py_RETURN_NONE;
}

static int gltf_code(PyObject *s, const char *const *names, int count) {
    if (s == NULL || !PyUnicode_Check(s)) return -1;
    for (int k = 0; k < count; k++)
        if (PyUnicode_CompareWithASCIIString(s, names[k]) == 0) return k;
    return -1;
}

static const char *const gltf_paths[] = {"translation", "rotation", "scale", "weights"};
static const char *const gltf_modes[] = {"STEP", "LINEAR", "CUBICSPLINE"};

/* One channel of a glTF animation by the rules of reader.plain_tracks: 1 with row = (node, path: index in
 * model.PATHS, mode: 0 STEP 1 LINEAR 2 CUBICSPLINE, input, output), 0 for a channel that is not ours (no node,
 * another path), -1 for one that is not plain or holds anything this declines. */
static int gltf_track(PyObject *ch, PyObject *samplers, long long nodes, long long *row) {
    PyObject *target, *node_o, *path_o;
    if (!PyDict_CheckExact(ch) || (target = gltf_get(ch, K_TARGET)) == NULL || !PyDict_CheckExact(target)) return -1;
    node_o = gltf_get(target, K_NODE);
    path_o = gltf_get(target, K_PATH);
    if (node_o == NULL || node_o == Py_None) return 0;  /* animation pointers are not ours */
    if (path_o != NULL && path_o != Py_None && !PyUnicode_CheckExact(path_o)) return -1;
    const int path = gltf_code(path_o, gltf_paths, 4);
    if (path < 0) return 0;  /* unknown paths are not ours */
    long long node, si, ti, oi;
    if (!gltf_int(target, K_NODE, -1, 0, &node) || node >= nodes || !gltf_int(ch, K_SAMPLER, -1, 0, &si)
        || si >= PyList_GET_SIZE(samplers))
        return -1;
    PyObject *gs = PyList_GET_ITEM(samplers, si);
    if (!PyDict_CheckExact(gs)) return -1;
    PyObject *mode_o = gltf_get(gs, K_INTERPOLATION);
    const int mode = mode_o == NULL ? 1 : gltf_code(mode_o, gltf_modes, 3);
    if (mode < 0 || !gltf_int(gs, K_INPUT, -1, 1, &ti) || !gltf_int(gs, K_OUTPUT, -1, 1, &oi)) return -1;
    row[0] = node;
    row[1] = path;
    row[2] = mode;
    row[3] = ti;
    row[4] = oi;
    return 1;
}

/* gltf_tracks(channels, samplers, node_count): the plain channels of a glTF animation as bytes of int64 rows
 * (gltf_track's), the channels without a node or with another path left out, by the rules of
 * reader.plain_tracks (its Python reference); None when a channel is not plain or holds anything this declines
 * (the caller then asks plain_tracks, which decides). */
static PyObject *gltf_tracks(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    long long nodes;
    if (n != 3 || !PyList_Check(args[0]) || !PyList_Check(args[1]) || !PyLong_Check(args[2])
        || (nodes = PyLong_AsLongLong(args[2])) < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "gltf_tracks(channels: list, samplers: list, node_count: int)");
        return NULL;
    }
    if (!gltf_init_keys()) return NULL;
    PyObject *channels = args[0], *samplers = args[1];
    const Py_ssize_t m = PyList_GET_SIZE(channels);
    gltf_learn_first(channels, 0, NULL);
    gltf_learn_first(samplers, 0, NULL);
    PyObject *out = PyBytes_FromStringAndSize(NULL, m * 5 * (Py_ssize_t)sizeof(long long));
    if (!out) return NULL;
    long long *row = (long long *)PyBytes_AS_STRING(out);
    Py_ssize_t kept = 0;
    for (Py_ssize_t k = 0; k < m; k++) {
        const int got = gltf_track(PyList_GET_ITEM(channels, k), samplers, nodes, row);
        if (got < 0) {
            PyErr_Clear();
            Py_DECREF(out);
            Py_RETURN_NONE;
        }
        row += 5 * got;
        kept += got;
    }
    if (_PyBytes_Resize(&out, kept * 5 * (Py_ssize_t)sizeof(long long)) < 0) return NULL;
    return out;
}

/* gltf_gather(buffer, runs, itemsize): one bytearray holding, one after another, the runs (int64 rows of
 * gltf_runs: buffer, first byte, count, width, componentType; all of this one buffer) of count * width items
 * of ``itemsize`` bytes each; ValueError for a run outside the buffer.  One copy for many small accessors
 * (accessors.read_plain_many). */
static PyObject *gltf_gather(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    long long size;
    if (n != 3 || !PyBytes_Check(args[1]) || (size = PyLong_AsLongLong(args[2])) <= 0 || size > 8) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "gltf_gather(buffer, runs: bytes, itemsize: int)");
        return NULL;
    }
    Py_buffer v;
    if (PyObject_GetBuffer(args[0], &v, PyBUF_SIMPLE) < 0) return NULL;
    const long long *row = (const long long *)PyBytes_AS_STRING(args[1]);
    const Py_ssize_t m = PyBytes_GET_SIZE(args[1]) / (5 * (Py_ssize_t)sizeof(long long));
    long long total = 0;
    for (Py_ssize_t k = 0; k < m; k++) {
        const long long first = row[5 * k + 1], count = row[5 * k + 2], width = row[5 * k + 3];
        /* the bounds before the product: count < 2**40, width <= 16 and size <= 8 keep it below 2**47 */
        if (first < 0 || count < 0 || count >= GLTF_BIG || width < 0 || width > 16 || first > v.len
            || count * width * size > v.len - first) {
            PyBuffer_Release(&v);
            PyErr_SetString(PyExc_ValueError, "gltf_gather: a run outside the buffer");
            return NULL;
        }
        total += count * width * size;
    }
    PyObject *out = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)total);
    if (out) {
        char *dst = PyByteArray_AS_STRING(out);
        for (Py_ssize_t k = 0; k < m; k++) {
            const long long bytes = row[5 * k + 2] * row[5 * k + 3] * size;
            memcpy(dst, (const char *)v.buf + row[5 * k + 1], (size_t)bytes);
            dst += bytes;
        }
    }
    PyBuffer_Release(&v);
    return out;
}

/* one_hot_rows(values, count): the key frames (a bytearray of int32) of a C-contiguous float32 weights output of
 * ``count`` keys (its size a multiple of count, at least one weight a key) when every key is a single 1 and zeros,
 * the index of its 1 each, as anim.sampling.one_hot_frames gives them; None when a key is not (or for any other
 * array: the caller then asks NumPy).  One pass, no (K, M) copy (io.gltf.animation.read_sampler). */
static PyObject *one_hot_rows(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    long long count;
    if (n != 2 || (count = PyLong_AsLongLong(args[1])) <= 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "one_hot_rows(values, count > 0)");
        return NULL;
    }
    Py_buffer v;
    if (PyObject_GetBuffer(args[0], &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        Py_RETURN_NONE;
    }
    const Py_ssize_t items = v.len / 4;
    if (fmt_kind(&v) != 'f' || v.itemsize != 4 || items == 0 || items % count) {
        PyBuffer_Release(&v);
        Py_RETURN_NONE;
    }
    const Py_ssize_t width = items / (Py_ssize_t)count;
    PyObject *out = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)count * 4);
    if (!out) {
        PyBuffer_Release(&v);
        return NULL;
    }
    int32_t *frames = (int32_t *)PyByteArray_AS_STRING(out);
    const float *w = v.buf;
    int ok = 1;
    for (long long k = 0; k < count && ok; k++) {
        const float *row = w + k * width;
        Py_ssize_t ones = 0, at = 0;
        for (Py_ssize_t j = 0; j < width; j++) {
            if (row[j] == 1.0f) {
                if (!ones) at = j;
                ones++;
            } else if (row[j] != 0.0f) {
                ok = 0;
            }
        }
        frames[k] = (int32_t)at;
        ok &= ones == 1;
    }
    PyBuffer_Release(&v);
    if (!ok) {
        Py_DECREF(out);
        Py_RETURN_NONE;
    }
    return out;
}

/* ------------------------------------------------------------------ scene objects in bulk (scene.model) */

/* instances(cls, template, names, columns): for each k, cls.__new__(cls) whose __dict__ is updated with the dict
 * ``template`` and then gets names[j] = columns[j][k] for every j, in that order: what
 * ``obj = cls.__new__(cls); obj.__dict__.update(template); obj.__dict__[name] = value ...`` makes (a dataclass
 * built without its __init__, scene.model's Sampler / Channel / Node in bulk).  ``names`` a tuple of str,
 * ``columns`` a tuple of as many lists, all of one length (ValueError otherwise, as zip(strict=True)). */
static PyObject *instances(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    if (n != 4 || !PyType_Check(args[0]) || !PyDict_Check(args[1]) || !PyTuple_CheckExact(args[2])
        || !PyTuple_CheckExact(args[3]) || PyTuple_GET_SIZE(args[2]) != PyTuple_GET_SIZE(args[3])) {
        PyErr_SetString(PyExc_TypeError, "instances(cls, template: dict, names: tuple, columns: tuple of as many lists)");
        return NULL;
    }
    PyTypeObject *cls = (PyTypeObject *)args[0];
    PyObject *template = args[1], *names = args[2], *columns = args[3];
    const Py_ssize_t width = PyTuple_GET_SIZE(names);
    Py_ssize_t m = -1;
    for (Py_ssize_t j = 0; j < width; j++) {
        PyObject *col = PyTuple_GET_ITEM(columns, j);
        if (!PyUnicode_Check(PyTuple_GET_ITEM(names, j)) || !PyList_CheckExact(col)) {
            PyErr_SetString(PyExc_TypeError, "instances: names are str, columns are lists");
            return NULL;
        }
        if (m >= 0 && PyList_GET_SIZE(col) != m) {
            PyErr_SetString(PyExc_ValueError, "instances: columns of different lengths");
            return NULL;
        }
        m = PyList_GET_SIZE(col);
    }
    if (m < 0 || cls->tp_new == NULL) {
        PyErr_SetString(PyExc_TypeError, "instances: at least one column, of a class that can be made");
        return NULL;
    }
    PyObject *empty = PyTuple_New(0);
    PyObject *out = empty ? PyList_New(m) : NULL;
    if (!out) {
        Py_XDECREF(empty);
        return NULL;
    }
    for (Py_ssize_t k = 0; k < m; k++) {
        PyObject *obj = cls->tp_new(cls, empty, NULL);
        if (!obj) goto fail;
        PyList_SET_ITEM(out, k, obj);
        PyObject *d = PyObject_GenericGetDict(obj, NULL);
        if (!d) goto fail;
        int bad = PyDict_Update(d, template);
        for (Py_ssize_t j = 0; j < width && !bad; j++)
            bad = PyDict_SetItem(d, PyTuple_GET_ITEM(names, j), PyList_GET_ITEM(PyTuple_GET_ITEM(columns, j), k));
        Py_DECREF(d);
        if (bad) goto fail;
    }
    Py_DECREF(empty);
    return out;
fail:
    Py_DECREF(empty);
    Py_DECREF(out);
    return NULL;
}

/* owners_finite(arrays, ndarray): 1 when every distinct owner of the arrays' memory is a C-contiguous buffer whose
 * float items are all finite (finite_check), where an array's owner is its ``base`` when that is an exact
 * ``ndarray`` of an equal dtype, else the array itself (validate.finite_arrays' rule); -1 otherwise (an owner with
 * NaN or infinity, one that finite_check declines, an attribute missing): the caller then runs its own path.
 * Owners are told apart by identity (an open-addressing set of pointers). */
static PyObject *owners_finite(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    static PyObject *base_name, *dtype_name;
    if (n != 2 || !PyType_Check(args[1])) {
        PyErr_SetString(PyExc_TypeError, "owners_finite(arrays, ndarray)");
        return NULL;
    }
    if (!base_name && !(base_name = PyUnicode_InternFromString("base"))) return NULL;
    if (!dtype_name && !(dtype_name = PyUnicode_InternFromString("dtype"))) return NULL;
    PyObject *seq = PySequence_Fast(args[0], "owners_finite: a sequence of arrays");
    if (!seq) return NULL;
    const Py_ssize_t m = PySequence_Fast_GET_SIZE(seq);
    PyObject **items = PySequence_Fast_ITEMS(seq);
    size_t cap = 16;
    while (cap < 2 * (size_t)m) cap <<= 1;
    PyObject **seen = calloc(cap, sizeof(PyObject *));
    if (!seen) {
        Py_DECREF(seq);
        return PyErr_NoMemory();
    }
    long verdict = 1;
    for (Py_ssize_t i = 0; i < m && verdict == 1; i++) {
        PyObject *a = items[i], *owner = a;
        PyObject *b = PyObject_GetAttr(a, base_name);
        if (!b) {
            PyErr_Clear();
            verdict = -1;
            break;
        }
        if (b != Py_None && Py_TYPE(b) == (PyTypeObject *)args[1]) {
            PyObject *bt = PyObject_GetAttr(b, dtype_name), *at = bt ? PyObject_GetAttr(a, dtype_name) : NULL;
            int same = at ? (at == bt ? 1 : PyObject_RichCompareBool(bt, at, Py_EQ)) : -1;
            Py_XDECREF(bt);
            Py_XDECREF(at);
            if (same < 0) {
                PyErr_Clear();
                Py_DECREF(b);
                verdict = -1;
                break;
            }
            if (same) owner = b;
        }
        size_t h = ((size_t)owner >> 4) & (cap - 1);
        while (seen[h] && seen[h] != owner) h = (h + 1) & (cap - 1);
        if (!seen[h]) {
            seen[h] = owner;
            Py_buffer v;
            if (PyObject_GetBuffer(owner, &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND) < 0) {
                PyErr_Clear();
                verdict = -1;
            } else {
                verdict = finite_check(&v, NULL) == 1 ? 1 : -1;
                PyBuffer_Release(&v);
            }
        }
        Py_DECREF(b);  /* owner (a or b) stays alive: a is held by seq, and a holds b */
    }
    free(seen);
    Py_DECREF(seq);
    return PyLong_FromLong(verdict);
}

/* weights_ok(w, tol): 1 when the C-contiguous (V, K) float32 skin weights, 0 < K < 8, hold no item below 0 and
 * every row's sum s (float64, the row's items added in order from 0.0: validate.row_sums' numbers) is neither
 * 0 nor further than tol from 1 (NaN is neither, as NumPy's comparisons have it); 0 when one is; -1 for any
 * other array (the caller then asks NumPy).  One pass (fixups.normalise_weights, validate._check_meshes). */
static PyObject *weights_ok(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    double tol;
    if (n != 2 || ((tol = PyFloat_AsDouble(args[1])) == -1.0 && PyErr_Occurred())) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "weights_ok(w, tol)");
        return NULL;
    }
    Py_buffer v;
    if (PyObject_GetBuffer(args[0], &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND) < 0) {
        PyErr_Clear();
        return PyLong_FromLong(-1);
    }
    if (fmt_kind(&v) != 'f' || v.itemsize != 4 || v.ndim != 2 || v.shape[1] < 1 || v.shape[1] >= 8) {
        PyBuffer_Release(&v);
        return PyLong_FromLong(-1);
    }
    const float *w = v.buf;
    const Py_ssize_t rows = v.shape[0], k = v.shape[1];
    int ok = 1;
    for (Py_ssize_t r = 0; r < rows && ok; r++) {
        const float *row = w + r * k;
        double s = 0.0;
        for (Py_ssize_t j = 0; j < k; j++) {
            ok &= !(row[j] < 0.0f);
            s += (double)row[j];
        }
        ok &= !(s == 0.0) && !(fabs(s - 1.0) > tol);
    }
    PyBuffer_Release(&v);
    return PyLong_FromLong(ok);
}

/* gltf_key_tracks(channels, samplers, node_count, accessors, views, buffers, lo, hi, block, paths, modes,
 *                 samplers_made, channels_made, limit): reader.plain_animation's STEP / LINEAR translation / rotation /
 * scale animations in one call: the tracks (gltf_track), the runs of their inputs and outputs (gltf_run: float32
 * SCALAR inputs, float32 outputs of the path's width and the input's count), each input's key times as float64
 * (strictly increasing: increasing_check) and the outputs copied (the rotations' rows unit_check'ed within the
 * float32 bounds lo, hi), then (samplers, channels, finite) as reader.Reader.key_tracks makes them: the lists of
 * ``instances`` with samplers_made = (Sampler, template, ("times", "values", "interpolation")) and
 * channels_made = (Channel, template, ("sampler", "node", "path")), sampler k driving the k-th track, ``paths`` /
 * ``modes`` the str objects of model.PATHS and the glTF interpolations.  The times of an input and the values
 * of each width are rows of one block each, ``block(bytearray, width)`` (width 0: the float64 times) made into
 * an array that is sliced here, one view per input (its samplers share it) and per track.  A third item says
 * whether every key time and value is finite, a fourth the bytes of the arrays made (8 per key time of each
 * input, 4 per value of each track: reader.Reader.charge's count), which must not pass ``limit`` (checked as the
 * tracks are read, before anything is copied: one accessor may be the output of any number of tracks).  None for
 * anything else (a weights or CUBICSPLINE track, no track, a check failing, more than ``limit`` bytes, a field this
 * declines): the caller then runs the Python path, which decides (and gives its errors and warnings). */
typedef struct {
    long long track[5];       /* gltf_track's row */
    long long in[5], out[5];  /* gltf_run's rows of the input and the output */
    Py_ssize_t slot;          /* the input's index among the distinct inputs */
} KeyTrack;

/* block[a:b] */
static PyObject *slice_rows(PyObject *block, long long a, long long b) {
    PyObject *lo = PyLong_FromLongLong(a), *hi = lo ? PyLong_FromLongLong(b) : NULL;
    PyObject *sl = hi ? PySlice_New(lo, hi, NULL) : NULL;
    PyObject *out = sl ? PyObject_GetItem(block, sl) : NULL;
    Py_XDECREF(lo);
    Py_XDECREF(hi);
    Py_XDECREF(sl);
    return out;
}

/* ``instances(made[0], made[1], made[2], columns)`` of a tuple ``columns`` (NULL: an error is set): a new
 * reference, or NULL with an error set. */
static PyObject *made_of(PyObject *made, PyObject *columns) {
    if (!columns) return NULL;
    PyObject *argv[4] = {PyTuple_GET_ITEM(made, 0), PyTuple_GET_ITEM(made, 1), PyTuple_GET_ITEM(made, 2), columns};
    PyObject *out = instances(NULL, argv, 4);
    Py_DECREF(columns);
    return out;
}

/* Py_XDECREF of each of the ``count`` references. */
static void drop(PyObject **refs, int count) {
    for (int k = 0; k < count; k++) Py_XDECREF(refs[k]);
}

/* None, the error of a declined call cleared (the caller then runs its Python path). */
/* The bytes of each item of the list ``buffers`` held in *views (an array allocated here; *held of them held) and
 * their lengths as a new list *lens, for gltf_run (gltf_key_tracks, gltf_primitive): 1; 0 when one is not a buffer (the caller declines); -1 when an
 * allocation fails (an error set).  let_go(*views, *held, *lens) releases them, whatever this returned. */
static int hold_buffers(PyObject *buffers, Py_buffer **views, Py_ssize_t *held, PyObject **lens) {
    const Py_ssize_t nb = PyList_GET_SIZE(buffers);
    *held = 0;
    *lens = PyList_New(nb);
    *views = malloc((size_t)(nb ? nb : 1) * sizeof(Py_buffer));
    if (!*lens || !*views) {
        if (!PyErr_Occurred()) PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t b = 0; b < nb; b++) {
        PyObject *len;
        if (PyObject_GetBuffer(PyList_GET_ITEM(buffers, b), &(*views)[b], PyBUF_SIMPLE) < 0) return 0;
        *held = b + 1;
        if (!(len = PyLong_FromSsize_t((*views)[b].len))) return -1;
        PyList_SET_ITEM(*lens, b, len);
    }
    return 1;
}

static void let_go(Py_buffer *views, Py_ssize_t held, PyObject *lens) {
    for (Py_ssize_t b = 0; b < held; b++) PyBuffer_Release(&views[b]);
    free(views);
    Py_XDECREF(lens);
}

static PyObject *declined(void) {
    PyErr_Clear();
    Py_RETURN_NONE;
}

/* The tracks of an animation's channels with their runs (the checks of gltf_key_tracks) into tr, their distinct
 * inputs' first tracks into first, the counts into *kept / *distinct and the float32 items of each width into
 * items: 1, or 0 when one is not such a track, the arrays made of them would pass ``limit`` bytes (8 per key
 * time, 4 per value; each count below GLTF_BIG, so the sum, stopped once past limit, cannot overflow) or an
 * allocation fails. */
static int key_tracks_of(PyObject *const *args, long long nodes, PyObject *lens, long long limit, KeyTrack *tr,
                         Py_ssize_t *first, Py_ssize_t *kept, Py_ssize_t *distinct, long long *items) {
    static const int path_width[] = {3, 4, 3};
    const Py_ssize_t m = PyList_GET_SIZE(args[0]);
    size_t cap = 16;
    while (cap < 2 * (size_t)m) cap <<= 1;
    Py_ssize_t *table = malloc(cap * sizeof(Py_ssize_t));  /* open addressing: the slot of an input, -1 free */
    if (!table) {
        PyErr_NoMemory();
        return 0;
    }
    for (size_t h = 0; h < cap; h++) table[h] = -1;
    int ok = 1;
    for (Py_ssize_t k = 0; k < m && ok; k++) {
        KeyTrack *t = tr + *kept;
        const int got = gltf_track(PyList_GET_ITEM(args[0], k), args[1], nodes, t->track);
        if (got <= 0) {
            ok = got == 0;
            continue;
        }
        const long long path = t->track[1], mode = t->track[2];
        size_t h = ((size_t)t->track[3] * (size_t)0x9E3779B97F4A7C15ull) & (cap - 1);
        while (table[h] >= 0 && tr[first[table[h]]].track[3] != t->track[3]) h = (h + 1) & (cap - 1);
        if (table[h] >= 0) {  /* an input seen before: its run */
            memcpy(t->in, tr[first[table[h]]].in, sizeof t->in);
        } else if (!gltf_run(args[3], args[4], lens, t->track[3], t->in) || t->in[4] != 5126 || t->in[3] != 1) {
            ok = 0;
            continue;
        }
        if (path > 2 || mode > 1 || !gltf_run(args[3], args[4], lens, t->track[4], t->out) || t->out[4] != 5126
            || t->out[3] != path_width[path] || t->out[2] != t->in[2]) {
            ok = 0;
            continue;
        }
        if (table[h] < 0) {
            table[h] = *distinct;
            first[(*distinct)++] = *kept;
            items[0] += t->in[2];
        }
        t->slot = table[h];
        items[t->out[3]] += t->out[2] * t->out[3];
        (*kept)++;
        ok = 8 * items[0] + 4 * (items[3] + items[4]) <= limit;
    }
    free(table);
    return ok && *kept > 0;
}

/* The Python int o into *v, clamped to the range of long long (a count or a byte budget past it bounds
 * nothing more): 1; 0 for anything else, no error set (the caller raises TypeError). */
static int arg_clamped(PyObject *o, long long *v) {
    int overflow = 0;
    if (!PyLong_Check(o)) return 0;
    *v = PyLong_AsLongLongAndOverflow(o, &overflow);
    if (overflow) *v = overflow > 0 ? LLONG_MAX : LLONG_MIN;
    return !(*v == -1 && PyErr_Occurred());
}

static PyObject *gltf_key_tracks(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    long long nodes, limit;
    double lo_d, hi_d;
    if (n != 14 || !PyList_Check(args[0]) || !PyList_Check(args[1]) || !arg_clamped(args[2], &nodes) || nodes < 0
        || !PyList_Check(args[3]) || !PyList_Check(args[4])
        || !PyList_Check(args[5]) || arg_float(args[6], &lo_d) < 0 || arg_float(args[7], &hi_d) < 0
        || !PyCallable_Check(args[8]) || !PyTuple_CheckExact(args[9]) || PyTuple_GET_SIZE(args[9]) != 4
        || !PyTuple_CheckExact(args[10]) || PyTuple_GET_SIZE(args[10]) != 3 || !PyTuple_CheckExact(args[11])
        || PyTuple_GET_SIZE(args[11]) != 3 || !PyTuple_CheckExact(args[12]) || PyTuple_GET_SIZE(args[12]) != 3
        || !arg_clamped(args[13], &limit)) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "gltf_key_tracks(channels, samplers, node_count, accessors, views, buffers, "
                                             "lo, hi, block, paths, modes, samplers_made, channels_made, limit)");
        return NULL;
    }
    if (!gltf_init_keys()) return NULL;
    PyObject *buffers = args[5];
    const float lo = (float)lo_d, hi = (float)hi_d;
    const Py_ssize_t m = PyList_GET_SIZE(args[0]);
    PyObject *result = NULL, *lens = NULL, *bytes[5] = {NULL, NULL, NULL, NULL, NULL};
    PyObject *blocks[5] = {NULL, NULL, NULL, NULL, NULL}, *cols[6] = {NULL, NULL, NULL, NULL, NULL, NULL}, *slots = NULL;
    Py_buffer *views = NULL;  /* the buffers' bytes, held */
    Py_ssize_t held = 0;
    KeyTrack *tr = malloc((size_t)(m ? m : 1) * sizeof(KeyTrack));
    Py_ssize_t *first = malloc((size_t)(m ? m : 1) * sizeof(Py_ssize_t));
    Py_ssize_t kept = 0, distinct = 0;
    long long items[5] = {0, 0, 0, 0, 0};  /* [0]: key times, [3] / [4]: the float32 values of width 3 / 4 */
    int bad = 0, finite = 1;
    if (!tr || !first) {
        PyErr_NoMemory();
        goto fail;
    }
    gltf_learn_first(args[0], 0, NULL);
    gltf_learn_first(args[1], 0, NULL);
    gltf_learn_first(args[3], 0, args[4]);
    const int holding = hold_buffers(buffers, &views, &held, &lens);
    if (holding <= 0) {
        if (holding == 0) goto decline;
        goto fail;
    }
    if (!key_tracks_of(args, nodes, lens, limit, tr, first, &kept, &distinct, items)) goto decline;
    for (int w = 0; w < 5; w++)
        if ((w == 0 || items[w]) && !(bytes[w] = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)(items[w] * (w ? 4 : 8)))))
            goto fail;
    double *tt = (double *)PyByteArray_AS_STRING(bytes[0]);
    for (Py_ssize_t s = 0; s < distinct && !bad; s++) {  /* the key times, float64, strictly increasing */
        const KeyTrack *t = tr + first[s];
        const float *src = (const float *)((const char *)views[t->in[0]].buf + t->in[1]);
        for (long long k = 0; k < t->in[2]; k++) tt[k] = (double)src[k];
        bad |= !times_increasing(tt, (Py_ssize_t)t->in[2]);
        finite &= floats_finite(src, (Py_ssize_t)t->in[2]);
        tt += t->in[2];
    }
    float *dst[5] = {NULL, NULL, NULL, NULL, NULL};
    for (int w = 3; w < 5; w++) dst[w] = bytes[w] ? (float *)PyByteArray_AS_STRING(bytes[w]) : NULL;
    for (Py_ssize_t k = 0; k < kept && !bad; k++) {  /* the outputs, the rotations plainly of unit length */
        const KeyTrack *t = tr + k;
        const long long w = t->out[3];
        memcpy(dst[w], (const char *)views[t->out[0]].buf + t->out[1], (size_t)(t->out[2] * w * 4));
        if (t->track[1] == 1) bad |= !quats_unit(dst[w], (Py_ssize_t)t->out[2], lo, hi);
        finite &= floats_finite(dst[w], (Py_ssize_t)(t->out[2] * w));
        dst[w] += t->out[2] * w;
    }
    if (bad) goto decline;
    for (int w = 0; w < 5; w++)
        if (bytes[w] && !(blocks[w] = PyObject_CallFunction(args[8], "Oi", bytes[w], w))) goto fail;
    if (!(slots = PyList_New(distinct))) goto fail;
    long long at = 0;
    for (Py_ssize_t s = 0; s < distinct; s++) {  /* one times array per input */
        const long long count = tr[first[s]].in[2];
        PyObject *piece = slice_rows(blocks[0], at, at + count);
        if (!piece) goto fail;
        PyList_SET_ITEM(slots, s, piece);
        at += count;
    }
    for (int j = 0; j < 6; j++)  /* times, values, interpolation | sampler, node, path */
        if (!(cols[j] = PyList_New(kept))) goto fail;
    long long row_at[5] = {0, 0, 0, 0, 0};
    for (Py_ssize_t k = 0; k < kept; k++) {
        const KeyTrack *t = tr + k;
        const long long w = t->out[3];
        PyObject *fixed[3] = {PyList_GET_ITEM(slots, t->slot), PyTuple_GET_ITEM(args[10], t->track[2]),
                              PyTuple_GET_ITEM(args[9], t->track[1])};
        for (int j = 0; j < 3; j++) {
            Py_INCREF(fixed[j]);
            PyList_SET_ITEM(cols[j == 0 ? 0 : j == 1 ? 2 : 5], k, fixed[j]);
        }
        PyObject *values = slice_rows(blocks[w], row_at[w], row_at[w] + t->out[2]);
        PyObject *index = values ? PyLong_FromSsize_t(k) : NULL, *node = index ? PyLong_FromLongLong(t->track[0]) : NULL;
        row_at[w] += t->out[2];
        if (!node) {
            Py_XDECREF(values);
            Py_XDECREF(index);
            goto fail;  /* (the lists' unset items are NULL: freed as nothing) */
        }
        PyList_SET_ITEM(cols[1], k, values);
        PyList_SET_ITEM(cols[3], k, index);
        PyList_SET_ITEM(cols[4], k, node);
    }
    PyObject *smps = made_of(args[11], PyTuple_Pack(3, cols[0], cols[1], cols[2]));
    PyObject *chs = smps ? made_of(args[12], PyTuple_Pack(3, cols[3], cols[4], cols[5])) : NULL;
    if (chs) result = Py_BuildValue("(OOOL)", smps, chs, finite ? Py_True : Py_False,
                                    8 * items[0] + 4 * (items[3] + items[4]));
    Py_XDECREF(smps);
    Py_XDECREF(chs);
    goto done;
decline:
    result = declined();
    goto done;
fail:
    Py_CLEAR(result);
done:
    let_go(views, held, lens);
    free(tr);
    free(first);
    Py_XDECREF(slots);
    drop(bytes, 5);
    drop(blocks, 5);
    drop(cols, 6);
    return result;
}

/* ------------------------------------------------------------------ glTF nodes (reader.Reader.nodes) */

/* The number of a JSON item into *out as NumPy's float64 conversion makes it: an exact float, or an exact int of
 * magnitude under 2**53 (exactly a double): 1; 0 for anything else (the caller declines). */
static int json_number(PyObject *v, double *out) {
    if (PyFloat_CheckExact(v)) {
        *out = PyFloat_AS_DOUBLE(v);
        return 1;
    }
    if (PyLong_CheckExact(v)) {
        int overflow = 0;
        const long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
        if (overflow || (x == -1 && PyErr_Occurred()) || x >= ((long long)1 << 53) || x <= -((long long)1 << 53)) {
            PyErr_Clear();
            return 0;
        }
        *out = (double)x;
        return 1;
    }
    return 0;
}

/* d[key] as ``size`` numbers into out (left as it is when absent or None): 1, or 0 for anything but an exact list
 * of ``size`` json_number items. */
static int json_row(PyObject *d, PyObject *key, int size, double *out) {
    PyObject *v = PyDict_GetItemWithError(d, key);
    if (v == NULL) return !PyErr_Occurred();
    if (v == Py_None) return 1;
    if (!PyList_CheckExact(v) || PyList_GET_SIZE(v) != size) return 0;
    for (int j = 0; j < size; j++)
        if (!json_number(PyList_GET_ITEM(v, j), out + j)) return 0;
    return 1;
}

/* gltf_nodes(nodes, rows, made, tol): the Scene nodes of a document's JSON node objects, (nodes, the indices of
 * those naming a mesh), as reader.Reader.nodes makes them when every node is plain (its parents from the
 * children lists, then Reader.plain_nodes, its Python reference): every node an exact dict with no matrix (or
 * null), a str name or none, translation / rotation / scale absent, null or a list of 3 / 4 / 3 exact floats or
 * ints (under 2**53), children absent, null or a list of exact ints naming nodes in range (no node twice, none
 * itself), extras an exact dict (copied), another value or none, and every rotation plainly of unit length (its
 * float64 length within tol of 1).  The transforms are the rows of three blocks, ``rows(bytearray, width)``
 * making each an (N, width) float64 array; ``made``: (Node, template, names) for ``instances`` (names: name,
 * parent, translation, rotation, scale, extras).  None for anything else: the caller then reads the nodes in
 * Python, with its errors and warnings. */
static PyObject *gltf_nodes(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    static const char *const names[] = {"name", "children", "matrix", "translation", "rotation", "scale", "extras", "mesh"};
    static PyObject *keys[8];
    double tol;
    if (n != 4 || !PyList_Check(args[0]) || !PyCallable_Check(args[1]) || !PyTuple_CheckExact(args[2])
        || PyTuple_GET_SIZE(args[2]) != 3 || arg_float(args[3], &tol) < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "gltf_nodes(nodes: list, rows, made: tuple, tol)");
        return NULL;
    }
    for (int k = 0; k < 8; k++)
        if (!keys[k] && !(keys[k] = PyUnicode_InternFromString(names[k]))) return NULL;
    PyObject *nodes = args[0];
    const Py_ssize_t m = PyList_GET_SIZE(nodes);
    if (m == 0) Py_RETURN_NONE;
    PyObject *result = NULL, *bytes[3] = {NULL, NULL, NULL}, *blocks[3] = {NULL, NULL, NULL}, *cols[6] = {NULL, NULL, NULL, NULL, NULL, NULL};
    PyObject *meshes = NULL;
    static const int widths[3] = {3, 4, 3};
    static const double defaults[3][4] = {{0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 1.0}, {1.0, 1.0, 1.0, 0.0}};
    Py_ssize_t *parents = malloc((size_t)m * sizeof(Py_ssize_t));
    if (!parents) return PyErr_NoMemory();
    for (Py_ssize_t i = 0; i < m; i++) parents[i] = -1;
    gltf_learn_names(PyList_GET_ITEM(nodes, 0), keys, 8);
    for (int j = 0; j < 3; j++)
        if (!(bytes[j] = PyByteArray_FromStringAndSize(NULL, m * widths[j] * (Py_ssize_t)sizeof(double)))) goto fail;
    if (!(cols[0] = PyList_New(m)) || !(cols[5] = PyList_New(m)) || !(meshes = PyList_New(0))) goto fail;
    for (Py_ssize_t i = 0; i < m; i++) {
        PyObject *d = PyList_GET_ITEM(nodes, i), *v;
        if (!PyDict_CheckExact(d)) goto decline;
        if ((v = PyDict_GetItemWithError(d, keys[2])) != NULL && v != Py_None) goto decline;  /* a matrix */
        if ((v = PyDict_GetItemWithError(d, keys[1])) != NULL && v != Py_None) {  /* children */
            if (!PyList_CheckExact(v)) goto decline;
            for (Py_ssize_t k = 0; k < PyList_GET_SIZE(v); k++) {
                PyObject *c = PyList_GET_ITEM(v, k);
                int overflow = 0;
                if (!PyLong_CheckExact(c)) goto decline;
                const long long ci = PyLong_AsLongLongAndOverflow(c, &overflow);
                if (overflow || ci < 0 || ci >= m || ci == i || parents[ci] >= 0) goto decline;
                parents[ci] = i;
            }
        }
        PyObject *name = PyDict_GetItemWithError(d, keys[0]);
        if (name == NULL || name == Py_None || (PyUnicode_CheckExact(name) && PyUnicode_GET_LENGTH(name) == 0)) {
            name = PyUnicode_FromStringAndSize(NULL, 0);  /* name or "" */
            if (!name) goto fail;
        } else if (PyUnicode_CheckExact(name)) {
            Py_INCREF(name);
        } else {
            goto decline;
        }
        PyList_SET_ITEM(cols[0], i, name);
        for (int j = 0; j < 3; j++) {
            double *row = (double *)PyByteArray_AS_STRING(bytes[j]) + i * widths[j];
            memcpy(row, defaults[j], (size_t)widths[j] * sizeof(double));
            if (!json_row(d, keys[3 + j], widths[j], row)) goto decline;
        }
        const double *q = (const double *)PyByteArray_AS_STRING(bytes[1]) + i * 4;
        const double length = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(fabs(length - 1.0) <= tol)) goto decline;  /* not plainly unit: the Python path warns or refuses */
        PyObject *extras = PyDict_GetItemWithError(d, keys[6]);
        if (extras != NULL && PyDict_Check(extras) && !PyDict_CheckExact(extras)) goto decline;
        extras = extras != NULL && PyDict_CheckExact(extras) && PyDict_GET_SIZE(extras) ? PyDict_Copy(extras) : PyDict_New();
        if (!extras) goto fail;
        PyList_SET_ITEM(cols[5], i, extras);
        if ((v = PyDict_GetItemWithError(d, keys[7])) != NULL && v != Py_None) {
            PyObject *index = PyLong_FromSsize_t(i);
            if (!index || PyList_Append(meshes, index) < 0) {
                Py_XDECREF(index);
                goto fail;
            }
            Py_DECREF(index);
        }
        if (PyErr_Occurred()) goto decline;
    }
    if (!(cols[1] = PyList_New(m))) goto fail;
    for (Py_ssize_t i = 0; i < m; i++) {
        PyObject *p = PyLong_FromSsize_t(parents[i]);
        if (!p) goto fail;
        PyList_SET_ITEM(cols[1], i, p);
    }
    for (int j = 0; j < 3; j++) {
        if (!(blocks[j] = PyObject_CallFunction(args[1], "Oi", bytes[j], widths[j]))) goto fail;
        if (!(cols[2 + j] = PySequence_List(blocks[j]))) goto fail;
        if (PyList_GET_SIZE(cols[2 + j]) != m) {
            PyErr_SetString(PyExc_ValueError, "gltf_nodes: rows() gave another number of rows");
            goto fail;
        }
    }
    PyObject *made = made_of(args[2], PyTuple_Pack(6, cols[0], cols[1], cols[2], cols[3], cols[4], cols[5]));
    if (made) {
        result = PyTuple_Pack(2, made, meshes);
        Py_DECREF(made);
    }
    goto done;
decline:
    result = declined();
    goto done;
fail:
    Py_CLEAR(result);
done:
    free(parents);
    drop(bytes, 3);
    drop(blocks, 3);
    drop(cols, 6);
    Py_XDECREF(meshes);
    return result;
}

/* ------------------------------------------------------------------ glTF primitives (reader.Reader.primitive) */

enum { P_ATTRIBUTES, P_INDICES, P_MODE, P_MATERIAL, P_POSITION, P_NORMAL, P_TEXCOORD_0, P_COLOR_0, P_JOINTS_0,
       P_WEIGHTS_0, P_JOINTS_1, P_WEIGHTS_1, P_KEYS };
static PyObject *prim_keys[P_KEYS];
static const char *const prim_key_names[P_KEYS] = {"attributes", "indices", "mode", "material", "POSITION", "NORMAL",
                                                   "TEXCOORD_0", "COLOR_0", "JOINTS_0", "WEIGHTS_0", "JOINTS_1",
                                                   "WEIGHTS_1"};

/* d[key] as an absent value (None or no key: 0), a plain accessor's run into row (gltf_run: 1) or anything else
 * (another type, an accessor not plain or not of ``count`` elements when count >= 0: -1, the caller declines). */
static int prim_run(PyObject *d, int key, PyObject *accs, PyObject *views, PyObject *lens, long long count, long long *row) {
    PyObject *v = PyDict_GetItemWithError(d, prim_keys[key]);
    int overflow = 0;
    if (v == NULL) return PyErr_Occurred() ? -1 : 0;
    if (v == Py_None) return 0;
    if (!PyLong_CheckExact(v)) return -1;
    const long long i = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (overflow || !gltf_run(accs, views, lens, i, row) || (count >= 0 && row[2] != count)) return -1;
    return 1;
}

/* The array ``rows(count, kind, width)`` makes (kind 0: float32, 1: uint32, 2: uint16; a new C-contiguous
 * (count, width) array of its own memory, Reader's _vertex_rows) into *out, its writable bytes held in *view (the
 * caller releases them): 1, or 0 with an error set (another object, a buffer of another size). */
static int prim_array(PyObject *rows, long long count, int kind, int width, PyObject **out, Py_buffer *view) {
    static const int sizes[3] = {4, 4, 2};
    view->obj = NULL;
    if (!(*out = PyObject_CallFunction(rows, "Lii", count, kind, width))) return 0;
    if (PyObject_GetBuffer(*out, view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) {
        view->obj = NULL;
        return 0;
    }
    if (view->len != (Py_ssize_t)(count * width * sizes[kind])) {
        PyErr_SetString(PyExc_ValueError, "gltf_primitive: rows() gave an array of another size");
        return 0;
    }
    return 1;
}

/* The first ``keep`` of the unsigned indices of ``size`` bytes at src (unaligned) as uint32 into out; 1 when each
 * of the ``items`` (keep and those after) is below lim, else 0.  Loops of their own, each over one type (their
 * restrict pointers private: vectorised). */
static NOINLINE void widen8(const uint8_t *restrict s, long long n, uint32_t *restrict out) {
    for (long long k = 0; k < n; k++) out[k] = s[k];
}
static NOINLINE void widen16(const uint16_t *restrict s, long long n, uint32_t *restrict out) {
    for (long long k = 0; k < n; k++) out[k] = s[k];
}
static NOINLINE int below(const uint32_t *restrict x, long long n, uint32_t lim) {
    uint32_t bad = 0;
    for (long long k = 0; k < n; k++) bad |= x[k] >= lim;
    return !bad;
}
static int prim_indices(const char *src, int size, long long items, long long keep, uint32_t *out, long long lim) {
    uint32_t tail[2] = {0, 0};
    if (lim > UINT32_MAX) lim = UINT32_MAX;  /* (every uint32 below it, but 2**32 - 1 itself: checked as is) */
    for (long long k = keep; k < items; k++) {  /* the one or two items past the last whole triangle */
        if (size == 1) tail[k - keep] = ((const uint8_t *)src)[k];
        else if (size == 2) { uint16_t u; memcpy(&u, src + 2 * k, 2); tail[k - keep] = u; }
        else memcpy(&tail[k - keep], src + 4 * k, 4);
    }
    if (size == 1) widen8((const uint8_t *)src, keep, out);
    else if (size == 2 && ((uintptr_t)src & 1) == 0) widen16((const uint16_t *)(const void *)src, keep, out);
    else if (size == 2) for (long long k = 0; k < keep; k++) { uint16_t u; memcpy(&u, src + 2 * k, 2); out[k] = u; }
    else memcpy(out, src, (size_t)keep * 4);
    return below(out, keep, (uint32_t)lim) && below(tail, items - keep, (uint32_t)lim);
}

/* weights_ok's rule over (rows, 4) float32 weights: 1 when no item is below 0 and every row's float64 sum (from
 * 0.0, in order) is neither 0 nor further than tol from 1, else 0. */
static NOINLINE int weights_plain(const float *restrict w, long long rows, double tol) {
    int bad = 0;
    for (long long r = 0; r < rows; r++) {
        const float *x = w + 4 * r;
        const double s = (((0.0 + (double)x[0]) + (double)x[1]) + (double)x[2]) + (double)x[3];
        bad |= (x[0] < 0.0f) | (x[1] < 0.0f) | (x[2] < 0.0f) | (x[3] < 0.0f) | (s == 0.0) | (fabs(s - 1.0) > tol);
    }
    return !bad;
}

/* gltf_primitive(prim, name, accessors, views, buffers, tol, rows, made): the Scene mesh Reader.primitive makes of
 * the JSON primitive ``prim`` (a dict) of a mesh called ``name`` (``mesh.name or ""``) before its morph targets
 * (which the caller reads), when the primitive is plain: attributes a dict whose POSITION is a plain float32 VEC3
 * accessor (gltf_run) of V elements and whose NORMAL / TEXCOORD_0 (float32 VEC3 / VEC2), COLOR_0 (float32 VEC3 or
 * VEC4: a VEC3 gets alpha 1) and JOINTS_0 with WEIGHTS_0 (uint8 or uint16 VEC4, stored uint16, and float32 VEC4,
 * every weight >= 0 and each row's float64 sum neither 0 nor further than tol from 1: weights_ok's rule, what
 * fixups.normalise_weights leaves alone) are absent, null or plain accessors of V elements, no JOINTS_1 or
 * WEIGHTS_1; mode absent, null or 4; indices absent or null (0, 1, 2 ...) or a plain unsigned accessor whose
 * every item is below V (its items in threes, a last one or two dropped, as uint32); material absent, null or an
 * exact int.  The arrays are ``rows(count, kind, width)``'s, filled here (prim_array), the mesh
 * ``made`` = (Mesh, template, names) with names (name, positions, indices, normals, uvs, colors, joints,
 * weights, target_names, material, extras): its __dict__ the template's keys, in order, then these.  None for
 * anything else: the caller then runs the Python path, which decides (and gives its errors and warnings). */
static PyObject *gltf_primitive(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    double tol;
    if (n != 8 || !PyDict_Check(args[0]) || !PyList_Check(args[2]) || !PyList_Check(args[3]) || !PyList_Check(args[4])
        || arg_float(args[5], &tol) < 0 || !PyCallable_Check(args[6]) || !PyTuple_CheckExact(args[7])
        || PyTuple_GET_SIZE(args[7]) != 3 || !PyTuple_CheckExact(PyTuple_GET_ITEM(args[7], 2))
        || PyTuple_GET_SIZE(PyTuple_GET_ITEM(args[7], 2)) != 11 || !PyDict_Check(PyTuple_GET_ITEM(args[7], 1))) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "gltf_primitive(prim: dict, name, accessors: list, views: list, buffers: list, "
                                             "tol, rows, made: (cls, template, 11 names))");
        return NULL;
    }
    if (!gltf_init_keys()) return NULL;
    for (int k = 0; k < P_KEYS; k++)
        if (!prim_keys[k] && !(prim_keys[k] = PyUnicode_InternFromString(prim_key_names[k]))) return NULL;
    PyObject *prim = args[0], *accs = args[2], *views_list = args[3], *buffers = args[4], *rows = args[6];
    enum { A_POS, A_IDX, A_NRM, A_UV, A_COL, A_JNT, A_WTS, A_COUNT };
    PyObject *arrays[A_COUNT] = {NULL, NULL, NULL, NULL, NULL, NULL, NULL}, *result = NULL, *lens = NULL;
    PyObject *material = NULL;
    char *data[A_COUNT];
    Py_buffer bufs[A_COUNT];
    long long run[A_COUNT][5];
    int have[A_COUNT] = {0, 0, 0, 0, 0, 0, 0};
    for (int a = 0; a < A_COUNT; a++) bufs[a].obj = NULL;
    Py_buffer *views = NULL;
    Py_ssize_t held = 0;
    const int holding = hold_buffers(buffers, &views, &held, &lens);
    if (holding <= 0) {
        if (holding == 0) goto decline;
        goto fail;
    }
    gltf_learn_names(prim, prim_keys, P_KEYS);
    PyObject *attrs = PyDict_GetItemWithError(prim, prim_keys[P_ATTRIBUTES]), *v;
    if (attrs == NULL || !PyDict_CheckExact(attrs)) goto decline;
    gltf_learn_names(attrs, prim_keys, P_KEYS);
    if ((v = PyDict_GetItemWithError(attrs, prim_keys[P_POSITION])) != NULL && PyLong_CheckExact(v)) {
        const Py_ssize_t first = PyLong_AsSsize_t(v);
        if (first == -1) PyErr_Clear();
        gltf_learn_first(accs, first, views_list);
    }
    if ((v = PyDict_GetItemWithError(prim, prim_keys[P_MODE])) != NULL && v != Py_None
        && !(PyLong_CheckExact(v) && PyLong_AsLong(v) == 4))
        goto decline;
    PyObject *given = PyDict_GetItemWithError(prim, prim_keys[P_MATERIAL]);
    if (given == NULL || given == Py_None) given = Py_None;
    else if (!PyLong_CheckExact(given)) goto decline;
    material = Py_NewRef(given);  /* held: rows() below runs Python code, which may drop prim's own reference */
    if (PyErr_Occurred()) goto decline;
    static const int keys[A_COUNT] = {P_POSITION, P_INDICES, P_NORMAL, P_TEXCOORD_0, P_COLOR_0, P_JOINTS_0, P_WEIGHTS_0};
    if (prim_run(attrs, P_POSITION, accs, views_list, lens, -1, run[A_POS]) != 1 || run[A_POS][4] != 5126
        || run[A_POS][3] != 3)
        goto decline;
    const long long nv = run[A_POS][2];
    for (int a = A_IDX; a < A_COUNT; a++) {
        have[a] = prim_run(a == A_IDX ? prim : attrs, keys[a], accs, views_list, lens, a == A_IDX ? -1 : nv, run[a]);
        if (have[a] < 0) goto decline;
    }
    long long spare[5];
    if (prim_run(attrs, P_JOINTS_1, accs, views_list, lens, -1, spare) != 0
        || prim_run(attrs, P_WEIGHTS_1, accs, views_list, lens, -1, spare) != 0)
        goto decline;  /* a second set of influences: the Python path reads them */
    if ((have[A_NRM] && (run[A_NRM][4] != 5126 || run[A_NRM][3] != 3))
        || (have[A_UV] && (run[A_UV][4] != 5126 || run[A_UV][3] != 2))
        || (have[A_COL] && (run[A_COL][4] != 5126 || (run[A_COL][3] != 3 && run[A_COL][3] != 4)))
        || have[A_JNT] != have[A_WTS]
        || (have[A_JNT] && ((run[A_JNT][4] != 5121 && run[A_JNT][4] != 5123) || run[A_JNT][3] != 4
                            || run[A_WTS][4] != 5126 || run[A_WTS][3] != 4))
        || (have[A_IDX] && run[A_IDX][4] != 5121 && run[A_IDX][4] != 5123 && run[A_IDX][4] != 5125))
        goto decline;
    /* the arrays (the indices checked against V as they are copied, the weights as weights_ok checks them) */
    const long long items = have[A_IDX] ? run[A_IDX][2] * run[A_IDX][3] : nv, tri_items = items / 3 * 3;
    if (!prim_array(rows, tri_items / 3, 1, 3, &arrays[A_IDX], &bufs[A_IDX])) goto fail;
    data[A_IDX] = bufs[A_IDX].buf;
    uint32_t *tri = (uint32_t *)data[A_IDX];
    if (have[A_IDX]) {
        const char *src = (const char *)views[run[A_IDX][0]].buf + run[A_IDX][1];
        if (!prim_indices(src, gltf_itemsize(run[A_IDX][4]), items, tri_items, tri, nv))
            goto decline;  /* out of bounds: the Python path's FormatError */
    } else {
        for (long long k = 0; k < tri_items; k++) tri[k] = (uint32_t)k;
    }
    if (have[A_WTS]) {
        if (!prim_array(rows, nv, 0, 4, &arrays[A_WTS], &bufs[A_WTS])) goto fail;
        data[A_WTS] = bufs[A_WTS].buf;
        memcpy(data[A_WTS], (const char *)views[run[A_WTS][0]].buf + run[A_WTS][1], (size_t)(nv * 16));
        if (!weights_plain((const float *)data[A_WTS], nv, tol)) goto decline;  /* normalise_weights fixes or refuses */
    }
    if (!prim_array(rows, nv, 0, 3, &arrays[A_POS], &bufs[A_POS])) goto fail;
    data[A_POS] = bufs[A_POS].buf;
    memcpy(data[A_POS], (const char *)views[run[A_POS][0]].buf + run[A_POS][1], (size_t)(nv * 12));
    for (int a = A_NRM; a <= A_UV; a++) {
        if (!have[a]) continue;
        const Py_ssize_t bytes = (Py_ssize_t)(nv * run[a][3] * 4);
        if (!prim_array(rows, nv, 0, (int)run[a][3], &arrays[a], &bufs[a])) goto fail;
        data[a] = bufs[a].buf;
        memcpy(data[a], (const char *)views[run[a][0]].buf + run[a][1], (size_t)bytes);
    }
    if (have[A_COL]) {
        if (!prim_array(rows, nv, 0, 4, &arrays[A_COL], &bufs[A_COL])) goto fail;
        data[A_COL] = bufs[A_COL].buf;
        const char *src = (const char *)views[run[A_COL][0]].buf + run[A_COL][1];
        if (run[A_COL][3] == 4) {
            memcpy(data[A_COL], src, (size_t)(nv * 16));
        } else {
            const float one = 1.0f;
            for (long long r = 0; r < nv; r++) {
                memcpy(data[A_COL] + 16 * r, src + 12 * r, 12);
                memcpy(data[A_COL] + 16 * r + 12, &one, 4);
            }
        }
    }
    if (have[A_JNT]) {
        if (!prim_array(rows, nv, 2, 4, &arrays[A_JNT], &bufs[A_JNT])) goto fail;
        data[A_JNT] = bufs[A_JNT].buf;
        const char *src = (const char *)views[run[A_JNT][0]].buf + run[A_JNT][1];
        uint16_t *dst = (uint16_t *)data[A_JNT];
        if (run[A_JNT][4] == 5123) memcpy(dst, src, (size_t)(nv * 8));
        else for (long long k = 0; k < nv * 4; k++) dst[k] = ((const uint8_t *)src)[k];
    }
    PyObject *cls = PyTuple_GET_ITEM(args[7], 0), *names = PyTuple_GET_ITEM(args[7], 2);
    PyObject *target_names = PyList_New(0), *extras = target_names ? PyDict_New() : NULL;
    PyObject *values[11] = {args[1], arrays[A_POS], arrays[A_IDX], arrays[A_NRM], arrays[A_UV], arrays[A_COL],
                            arrays[A_JNT], arrays[A_WTS], target_names, material, extras};
    PyObject *empty = extras ? PyTuple_New(0) : NULL;
    PyObject *mesh = empty && PyType_Check(cls) && ((PyTypeObject *)cls)->tp_new
                     ? ((PyTypeObject *)cls)->tp_new((PyTypeObject *)cls, empty, NULL) : NULL;
    PyObject *d = mesh ? PyObject_GenericGetDict(mesh, NULL) : NULL;
    int bad = !d || PyDict_Update(d, PyTuple_GET_ITEM(args[7], 1));
    for (int j = 0; j < 11 && !bad; j++)
        bad = PyDict_SetItem(d, PyTuple_GET_ITEM(names, j), values[j] ? values[j] : Py_None);
    Py_XDECREF(d);
    Py_XDECREF(empty);
    Py_XDECREF(target_names);
    Py_XDECREF(extras);
    if (bad) {
        if (!PyErr_Occurred() || PyErr_ExceptionMatches(PyExc_AttributeError)) {  /* (a class without __dict__) */
            PyErr_Clear();
            PyErr_SetString(PyExc_TypeError, "gltf_primitive: made[0] cannot be made");
        }
        Py_XDECREF(mesh);
        goto fail;
    }
    result = mesh;
done:
    let_go(views, held, lens);
    Py_XDECREF(material);
    for (int a = 0; a < A_COUNT; a++) {
        if (bufs[a].obj) PyBuffer_Release(&bufs[a]);
        Py_XDECREF(arrays[a]);
    }
    return result;
decline:  /* (result is NULL until the mesh is made) */
    result = declined();
    goto done;
fail:
    goto done;
}

/* ------------------------------------------------------------------ smoothing-group normals (ops.normals) */

/* Sort idx[0..n) by key[idx] keeping equal keys in their order (np.lexsort's and np.unique's stable order):
 * insertion sort for short runs, a merge sort through tmp (n items) otherwise, so a vertex of any valence costs
 * n log n. */
static void stable_by_key(int64_t *idx, int64_t n, const int64_t *key, int64_t *tmp) {
    if (n <= 24) {
        for (int64_t i = 1; i < n; i++) {
            const int64_t c = idx[i], k = key[c];
            int64_t j = i;
            while (j > 0 && key[idx[j - 1]] > k) { idx[j] = idx[j - 1]; j--; }
            idx[j] = c;
        }
        return;
    }
    const int64_t half = n / 2;
    stable_by_key(idx, half, key, tmp);
    stable_by_key(idx + half, n - half, key, tmp);
    int64_t a = 0, b = half, o = 0;
    while (a < half && b < n) tmp[o++] = key[idx[b]] < key[idx[a]] ? idx[b++] : idx[a++];
    while (a < half) tmp[o++] = idx[a++];
    while (b < n) tmp[o++] = idx[b++];
    memcpy(idx, tmp, (size_t)n * sizeof(int64_t));
}

/* np.rint of |x| < 2**51 (round half to even, the default rounding mode): adding and taking away 1.5 * 2**52
 * leaves the nearest integer (nearbyint is a library call where SSE4.1 is not assumed); a unit normal's
 * component times 1e5 is far below that.  Larger or NaN: nearbyint itself. */
static double round_even(double x) {
    const double big = 6755399441055744.0;
    if (!(fabs(x) < 2251799813685248.0)) return nearbyint(x);
    volatile double y = x + big; /* kept apart from the subtraction whatever the compiler's floating-point flags */
    return y - big;
}

/* The unit normal of the sum s as corner_normals makes it (length: (x x + z z) + y y, its order; a zero length
 * divides by 1) into u; unit_key also its split key (_split: each component rounded to 1e-5, offset by 1e5, packed
 * in 18 bits).  Both return 0 when a component is not finite. */
static int unit_normal(const double *s, double *u) {
    const double len = sqrt((s[0] * s[0] + s[2] * s[2]) + s[1] * s[1]);
    const double d = len > 0 ? len : 1.0;
    u[0] = s[0] / d; u[1] = s[1] / d; u[2] = s[2] / d;
    return isfinite(u[0]) && isfinite(u[1]) && isfinite(u[2]);
}

static int unit_key(const double *s, double *u, int64_t *key) {
    if (!unit_normal(s, u)) return 0;
    const uint64_t r0 = (uint64_t)((int64_t)round_even(u[0] * 1e5) + 100000);
    const uint64_t r1 = (uint64_t)((int64_t)round_even(u[1] * 1e5) + 100000);
    const uint64_t r2 = (uint64_t)((int64_t)round_even(u[2] * 1e5) + 100000);
    *key = (int64_t)((r0 << 36) | (r1 << 18) | r2);
    return 1;
}

/* face_normals of one triangle: a = p1 - p0, b = p2 - p0, a x b written out. */
static void face_normal(const double *p0, const double *p1, const double *p2, double *n) {
    const double a0 = p1[0] - p0[0], a1 = p1[1] - p0[1], a2 = p1[2] - p0[2];
    const double b0 = p2[0] - p0[0], b1 = p2[1] - p0[1], b2 = p2[2] - p0[2];
    n[0] = a1 * b2 - a2 * b1;
    n[1] = a2 * b0 - a0 * b2;
    n[2] = a0 * b1 - a1 * b0;
}

/* smooth_normals(positions, vertex, groups, normals, source, inverse): compute_normals' corner normals and vertex
 * split in one pass, with the NumPy code's sums in its order (ops.normals: corner_normals, _shared_sums, _split).
 * positions (V, 3) float64 or float32; vertex (C,) int64 the corners' vertices (C = 3 F); groups (F,) int64 smoothing masks
 * (the low 32 bits count) or None.  Out, in their first n rows: normals (C, 3) float64 the unit normal and source
 * (C,) int64 the source vertex of each new vertex (ordered by source vertex, then by split key); inverse (C,)
 * int64 each corner's new vertex.  Each distinct sum (a vertex's without groups, a (vertex, mask) pair's, a flat
 * face's) is normalised once: corners of one sum have one normal.  Returns n, or -1 where NumPy is to answer: a
 * vertex out of range, a normal that is not finite, memory. */
static PyObject *smooth_normals(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    const char *usage = "smooth_normals(positions, vertex, groups, normals, source, inverse)";
    if (n != 6) { PyErr_SetString(PyExc_TypeError, usage); return NULL; }
    const int grouped = args[2] != Py_None;
    PyObject *arrays[6] = {args[0], args[1], grouped ? args[2] : args[1], args[3], args[4], args[5]};
    Py_buffer b[6];
    const char kinds[6] = {'f', 'i', 'i', 'f', 'i', 'i'};
    Py_ssize_t sizes[6] = {8, 8, 8, 8, 8, 8};
    const Py_ssize_t lens[6] = {-1, -1, -1, -1, -1, -1};
    int got = 0;
    PyObject *res = NULL;
    int64_t *mem = NULL;
    double *wide = NULL; /* float32 positions as float64 (exactly), as np.asarray(positions, np.float64) */
    Py_buffer peek;
    if (PyObject_GetBuffer(args[0], &peek, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) == 0) {
        if (peek.itemsize == 4) sizes[0] = 4;
        PyBuffer_Release(&peek);
    } else {
        if (PyErr_ExceptionMatches(PyExc_MemoryError)) return NULL; /* not "the wrong item type" of float32 */
        PyErr_Clear(); /* tag_buffers says what is wrong */
    }
    if (tag_buffers(arrays, b, kinds, sizes, lens, 6, 3, &got, usage) < 0) goto done;
    const int64_t nv = (int64_t)(b[0].len / (3 * sizes[0])), nc = (int64_t)(b[1].len / 8), nf = nc / 3;
    if (b[0].len != nv * 3 * sizes[0] || nc != nf * 3 || (grouped && b[2].len != nf * 8) || b[3].len != nc * 24 ||
        b[4].len != nc * 8 || b[5].len != nc * 8) {
        PyErr_SetString(PyExc_ValueError, "smooth_normals: (V, 3) positions, (3 F,) vertex, (F,) groups, (3 F, 3) "
                                          "normals, (3 F,) source and inverse");
        goto done;
    }
    const double *p = b[0].buf;
    const int64_t *vertex = b[1].buf, *groups = grouped ? b[2].buf : NULL;
    double *out = b[3].buf;
    int64_t *source = b[4].buf, *inverse = b[5].buf;
    long long result = -1;
    if (sizes[0] == 4) {
        wide = PyMem_Malloc((size_t)(3 * nv + 1) * sizeof(double));
        if (!wide) goto answer;
        const float *narrow = b[0].buf;
        for (int64_t k = 0; k < 3 * nv; k++) wide[k] = (double)narrow[k];
        p = wide;
    }
    if (!grouped) { /* bincount by vertex: 0.0 + each corner's face normal, in corner order; one normal a vertex */
        mem = PyMem_Malloc((size_t)(4 * nv + 1) * sizeof(int64_t) + (size_t)nv);
        if (!mem) goto answer;
        double *vs = (double *)mem;
        int64_t *index = (int64_t *)(vs + 3 * nv);
        unsigned char *used = (unsigned char *)(index + nv);
        memset(used, 0, (size_t)nv); /* a vertex's sum starts at 0.0 when its first corner comes */
        for (int64_t f = 0; f < nf; f++) {
            const int64_t i0 = vertex[3 * f], i1 = vertex[3 * f + 1], i2 = vertex[3 * f + 2];
            if (i0 < 0 || i0 >= nv || i1 < 0 || i1 >= nv || i2 < 0 || i2 >= nv) goto answer;
            double g[3];
            face_normal(p + 3 * i0, p + 3 * i1, p + 3 * i2, g);
            const int64_t corner[3] = {i0, i1, i2};
            for (int j = 0; j < 3; j++) {
                double *o = vs + 3 * corner[j];
                if (!used[corner[j]]) {
                    used[corner[j]] = 1;
                    o[0] = o[1] = o[2] = 0.0;
                }
                o[0] += g[0]; o[1] += g[1]; o[2] += g[2];
            }
        }
        int64_t count = 0;
        for (int64_t v = 0; v < nv; v++) {
            if (!used[v]) continue;
            if (!unit_normal(vs + 3 * v, out + 3 * count)) goto answer;
            source[count] = v;
            index[v] = count++;
        }
        for (int64_t c = 0; c < nc; c++) inverse[c] = index[vertex[c]];
        result = count;
        goto answer;
    }
    for (int64_t c = 0; c < nc; c++)
        if (vertex[c] < 0 || vertex[c] >= nv) goto answer;
    /* scratch: start (V + 1); order, tmp, key, ref (C each); face normals (3 F); the distinct unit normals (3 C)
     * and their keys (C); pair sums (3 C) */
    mem = PyMem_Malloc((size_t)(nv + 1 + 4 * nc + 3 * nf + 3 * nc + nc + 3 * nc + 1) * sizeof(int64_t));
    if (!mem) goto answer;
    int64_t *start = mem, *order = start + nv + 1, *tmp = order + nc, *key = tmp + nc, *ref = key + nc;
    double *fn = (double *)(ref + nc), *unit = fn + 3 * nf;
    int64_t *ukey = (int64_t *)(unit + 3 * nc);
    double *sums = (double *)(ukey + nc);
    int64_t nu = 0; /* distinct unit normals so far */
    for (int64_t f = 0; f < nf; f++)
        face_normal(p + 3 * vertex[3 * f], p + 3 * vertex[3 * f + 1], p + 3 * vertex[3 * f + 2], fn + 3 * f);
    memset(start, 0, (size_t)(nv + 1) * sizeof(int64_t)); /* corners by vertex, each vertex's in corner order */
    for (int64_t c = 0; c < nc; c++) start[vertex[c] + 1]++;
    for (int64_t v = 0; v < nv; v++) start[v + 1] += start[v];
    for (int64_t c = 0; c < nc; c++) order[start[vertex[c]]++] = c;
    for (int64_t v = nv; v > 0; v--) start[v] = start[v - 1];
    start[0] = 0;
    int64_t count = 0;
    for (int64_t c = 0; c < nc; c++) key[c] = (int64_t)((uint64_t)groups[c / 3] & 0xFFFFFFFFu);
    for (int64_t v = 0; v < nv; v++) {
        const int64_t s = start[v], e = start[v + 1], m_ = e - s;
        if (s == e) continue;
        int64_t *run = tmp; /* this vertex's corners by mask, then corner: its (vertex, mask) pairs in np.unique order */
        memcpy(run, order + s, (size_t)m_ * sizeof(int64_t));
        stable_by_key(run, m_, key, source); /* source, inverse: free scratch until the split */
        int64_t np_ = 0, *pair_end = inverse; /* pair k's corners: run[pair_end[k - 1] .. pair_end[k]) */
        for (int64_t i = 0; i < m_; np_++) { /* the pair sums: 0.0 + its corners' face normals in corner order */
            const int64_t m = key[run[i]];
            double x = 0.0, y = 0.0, z = 0.0;
            for (; i < m_ && key[run[i]] == m; i++) {
                const double *g = fn + 3 * (run[i] / 3);
                x += g[0]; y += g[1]; z += g[2];
            }
            sums[3 * np_] = x; sums[3 * np_ + 1] = y; sums[3 * np_ + 2] = z;
            pair_end[np_] = i;
        }
        for (int64_t k = 0, i = 0; k < np_; k++) { /* _shared_sums: 0.0 + the pairs sharing a bit, in mask order */
            const int64_t m = key[run[i]];
            if (m == 0) { /* flat faces: each corner its own face's normal */
                for (; i < pair_end[k]; i++, nu++) {
                    if (!unit_key(fn + 3 * (run[i] / 3), unit + 3 * nu, ukey + nu)) goto answer;
                    ref[run[i]] = nu;
                }
                continue;
            }
            double sum[3] = {0.0, 0.0, 0.0};
            for (int64_t q = 0; q < np_; q++) {
                if ((key[run[q ? pair_end[q - 1] : 0]] & m) != 0) {
                    sum[0] += sums[3 * q]; sum[1] += sums[3 * q + 1]; sum[2] += sums[3 * q + 2];
                }
            }
            if (!unit_key(sum, unit + 3 * nu, ukey + nu)) goto answer;
            for (; i < pair_end[k]; i++) ref[run[i]] = nu;
            nu++;
        }
    }
    for (int64_t c = 0; c < nc; c++) key[c] = ukey[ref[c]];
    for (int64_t v = 0; v < nv; v++) { /* _split: corners by (vertex, key), ties in corner order */
        const int64_t s = start[v], e = start[v + 1];
        stable_by_key(order + s, e - s, key, tmp);
        for (int64_t i = s; i < e; i++) {
            const int64_t c = order[i];
            if (i == s || key[c] != key[order[i - 1]]) {
                const double *u = unit + 3 * ref[c];
                out[3 * count] = u[0]; out[3 * count + 1] = u[1]; out[3 * count + 2] = u[2];
                source[count++] = v;
            }
            inverse[c] = count - 1;
        }
    }
    result = count;
answer:
    res = PyLong_FromLongLong(result);
done:
    PyMem_Free(wide);
    PyMem_Free(mem);
    for (int i = 0; i < got; i++) PyBuffer_Release(&b[i]);
    return res;
}

/* ------------------------------------------------------------------ 3DS triangle objects (io.tds.editor) */

static uint16_t tds_u16(const unsigned char *d) { return (uint16_t)(d[0] | d[1] << 8); }
static uint32_t tds_u32(const unsigned char *d) {
    return (uint32_t)d[0] | (uint32_t)d[1] << 8 | (uint32_t)d[2] << 16 | (uint32_t)d[3] << 24;
}

/* Every little-endian float32 of d[0 .. 4 n) finite (the exponent bits not all ones). */
static int tds_finite(const unsigned char *d, int64_t n) {
    for (int64_t k = 0; k < n; k += 256) { /* blocks without an exit inside: a loop the compiler vectorises */
        const int64_t stop = n - k < 256 ? n : k + 256;
        uint32_t bad = 0;
        for (int64_t j = k; j < stop; j++) {
            uint32_t u;
            memcpy(&u, d + 4 * j, 4); /* little-endian host (tds_tri declines otherwise) */
            bad |= (uint32_t)((u & 0x7F800000u) == 0x7F800000u);
        }
        if (bad) return 0;
    }
    return 1;
}

/* The chunk headers laid end to end in d[pos .. end), as chunks.children walks them: 0 where one would raise
 * (a stray tail, a length under 6, a chunk past end). */
static int tds_next(const unsigned char *d, int64_t pos, int64_t end, int *id, int64_t *stop) {
    if (end - pos < 6) return 0;
    const int64_t length = tds_u32(d + pos + 2);
    if (length < 6 || pos + length > end) return 0;
    *id = tds_u16(d + pos);
    *stop = pos + length;
    return 1;
}

/* A counted array in the chunk [s, e): u16 count at the body (s + 6), then count items of size bytes; the offset of
 * the items and the count, or 0 where editor._counted would raise (the count or the items past the chunk). */
static int tds_counted(const unsigned char *d, int64_t s, int64_t e, int64_t size, int64_t *off, int64_t *count) {
    if (s + 8 > e) return 0;
    *count = tds_u16(d + s + 6);
    *off = s + 8;
    return *off + *count * size <= e;
}

/* A copy of d[offset .. offset + size) as a bytearray, None where offset < 0 (no such chunk). */
static PyObject *tds_bytes(const unsigned char *d, int64_t offset, int64_t size) {
    if (offset < 0) { Py_INCREF(Py_None); return Py_None; }
    return PyByteArray_FromStringAndSize((const char *)d + offset, (Py_ssize_t)size);
}

/* tds_tri(data, start, end): the sub-chunks of a 0x4100 triangle object whose body is data[start:end], walked as
 * editor.read_tri_object walks them, or None where it is to walk them itself (anything it would raise on, a
 * second face list, a big-endian machine).  Returns (vertices, vertex flags, uvs, mesh matrix offset, mesh colour,
 * face corners, face flags, smoothing masks, [(material name, its faces), ...]): the arrays as bytearrays of their
 * little-endian items (float32 xyz, u16, float32 uv, -, -, u16 abc, u16, u32, int64 face numbers) or None for an
 * absent chunk, the offset and colour -1 for an absent chunk; every array lay inside its chunk, every float in it
 * is finite, every face index is below the vertex count and every material group's face below the face count. */
static PyObject *tds_tri(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    Py_ssize_t start, end;
    if (n != 3 || (start = PyLong_AsSsize_t(args[1])) == -1 || (end = PyLong_AsSsize_t(args[2])) == -1) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "tds_tri(data, start, end)");
        return NULL;
    }
    Py_buffer v;
    if (PyObject_GetBuffer(args[0], &v, PyBUF_SIMPLE) < 0) return NULL;
    PyObject *res = NULL, *groups = PyList_New(0);
    if (!groups) goto done;
    const unsigned char *d = v.buf;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    const int little = 1;
#else
    const int little = 0;
#endif
    int64_t vo = -1, nv = 0, fo = -1, nfl = 0, uo = -1, nu = 0, mo = -1, color = -1, faces = -1, nf = 0, so = -1;
    int id, ok = little && start >= 0 && start <= end && end <= v.len;
    for (int64_t pos = start, stop; ok && pos < end; pos = stop) {
        if (!tds_next(d, pos, end, &id, &stop)) { ok = 0; break; }
        if (id == 0x4110) { /* POINT_ARRAY */
            ok = tds_counted(d, pos, stop, 12, &vo, &nv) && tds_finite(d + vo, 3 * nv);
        } else if (id == 0x4111) { /* POINT_FLAG_ARRAY */
            ok = tds_counted(d, pos, stop, 2, &fo, &nfl);
        } else if (id == 0x4140) { /* TEX_VERTS */
            ok = tds_counted(d, pos, stop, 8, &uo, &nu) && tds_finite(d + uo, 2 * nu);
        } else if (id == 0x4160) { /* MESH_MATRIX */
            mo = pos + 6;
            ok = mo + 48 <= stop && tds_finite(d + mo, 12);
        } else if (id == 0x4165) { /* MESH_COLOR */
            ok = pos + 7 <= stop;
            if (ok) color = d[pos + 6];
        } else if (id == 0x4120) { /* FACE_ARRAY: the faces, then their material groups and smoothing */
            ok = faces < 0 && tds_counted(d, pos, stop, 8, &faces, &nf);
            for (int64_t sub = faces + 8 * nf, sub_stop; ok && sub < stop; sub = sub_stop) {
                if (!tds_next(d, sub, stop, &id, &sub_stop)) { ok = 0; break; }
                if (id == 0x4130) { /* MSH_MAT_GROUP: name, u16 count, count u16 face numbers */
                    const unsigned char *nul = memchr(d + sub + 6, 0, (size_t)(sub_stop - sub - 6));
                    if (!nul) { ok = 0; break; }
                    const int64_t at = nul - d + 1;
                    if (at + 2 > sub_stop) { ok = 0; break; }
                    const int64_t count = tds_u16(d + at);
                    if (at + 2 + 2 * count > sub_stop) { ok = 0; break; }
                    for (int64_t k = 0; k < count && ok; k++) ok = tds_u16(d + at + 2 + 2 * k) < nf;
                    if (!ok) break;
                    /* one call after another, each only without an exception pending; "N" hands both to
                     * Py_BuildValue, which drops them itself where it fails */
                    PyObject *name = PyUnicode_DecodeLatin1((const char *)d + sub + 6, nul - d - sub - 6, NULL);
                    PyObject *faces_of = name ? PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)(8 * count)) : NULL;
                    if (!faces_of) { Py_XDECREF(name); goto done; }
                    PyObject *item = Py_BuildValue("(NN)", name, faces_of);
                    if (!item) goto done;
                    int64_t *to = (int64_t *)PyByteArray_AS_STRING(faces_of);
                    for (int64_t k = 0; k < count; k++) to[k] = tds_u16(d + at + 2 + 2 * k);
                    if (PyList_Append(groups, item) < 0) { Py_DECREF(item); goto done; }
                    Py_DECREF(item);
                } else if (id == 0x4150) { /* SMOOTH_GROUP: a u32 mask per face */
                    so = sub + 6;
                    ok = so + 4 * nf <= sub_stop;
                }
            }
        }
    }
    for (int64_t k = 0; ok && k < nf; k++) /* face indices below the vertex count (read_tri_object's check) */
        ok = tds_u16(d + faces + 8 * k) < nv && tds_u16(d + faces + 8 * k + 2) < nv && tds_u16(d + faces + 8 * k + 4) < nv;
    if (!ok) {
        res = Py_None;
        Py_INCREF(res);
        goto done;
    }
    /* the arrays copied out of the file into aligned buffers (NumPy then takes them as they are) */
    PyObject *out[6] = {NULL, NULL, NULL, NULL, NULL, NULL};
    const int64_t offsets[6] = {vo, fo, uo, -1, -1, so}, sizes[6] = {12 * nv, 2 * nfl, 8 * nu, 6 * nf, 2 * nf, 4 * nf};
    int made = 1;
    for (int k = 0; k < 6 && made; k++) { /* one after another: none asked for with an exception pending */
        const int apart = (k == 3 || k == 4) && faces >= 0; /* the face corners and flags, filled below */
        out[k] = apart ? PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)sizes[k]) : tds_bytes(d, offsets[k], sizes[k]);
        made = out[k] != NULL;
    }
    if (made && faces >= 0) { /* u16 a, b, c, flags per face: the corners and the flags apart */
        unsigned char *abc = (unsigned char *)PyByteArray_AS_STRING(out[3]), *fl = (unsigned char *)PyByteArray_AS_STRING(out[4]);
        for (int64_t k = 0; k < nf; k++) {
            memcpy(abc + 6 * k, d + faces + 8 * k, 6);
            memcpy(fl + 2 * k, d + faces + 8 * k + 6, 2);
        }
    }
    if (made)
        res = Py_BuildValue("(NNNLLNNNO)", out[0], out[1], out[2], (long long)mo, (long long)color, out[3], out[4],
                            out[5], groups);
    else
        for (int k = 0; k < 6; k++) Py_XDECREF(out[k]);
done:
    Py_XDECREF(groups);
    PyBuffer_Release(&v);
    return res;
}

/* tds_chunks(data, start, end, chunk_type): the chunks laid end to end in data[start:end] as chunks.children yields
 * them, a list of chunk_type (a tuple subclass: chunks.Chunk) items (id, start, end), or None where children would
 * raise (a stray tail, a length under 6, a chunk past end) or end lies past the data: the generator then walks. */
static PyObject *tds_chunks(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    Py_ssize_t start, end;
    if (n != 4 || (start = PyLong_AsSsize_t(args[1])) == -1 || (end = PyLong_AsSsize_t(args[2])) == -1 ||
        !PyType_Check(args[3]) || !PyType_IsSubtype((PyTypeObject *)args[3], &PyTuple_Type)) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "tds_chunks(data, start, end, chunk_type)");
        return NULL;
    }
    PyTypeObject *type = (PyTypeObject *)args[3];
    Py_buffer v;
    if (PyObject_GetBuffer(args[0], &v, PyBUF_SIMPLE) < 0) return NULL;
    const unsigned char *d = v.buf;
    PyObject *res = NULL;
    Py_ssize_t count = 0;
    int id, ok = start >= 0 && end <= v.len;
    int64_t stop;
    for (int64_t pos = start; ok && pos < end; pos = stop, count++) ok = tds_next(d, pos, end, &id, &stop);
    if (!ok) {
        res = Py_None;
        Py_INCREF(res);
        goto done;
    }
    res = PyList_New(count);
    if (!res) goto done;
    Py_ssize_t k = 0;
    for (int64_t pos = start; pos < end; pos = stop, k++) {
        tds_next(d, pos, end, &id, &stop);
        /* one after another: none asked for with an exception pending */
        PyObject *item = type->tp_alloc(type, 3), *a = item ? PyLong_FromLong(id) : NULL;
        PyObject *b = a ? PyLong_FromLongLong(pos) : NULL, *c = b ? PyLong_FromLongLong(stop) : NULL;
        if (!c) {
            Py_XDECREF(item); Py_XDECREF(a); Py_XDECREF(b);
            Py_CLEAR(res);
            goto done;
        }
        PyTuple_SET_ITEM(item, 0, a);
        PyTuple_SET_ITEM(item, 1, b);
        PyTuple_SET_ITEM(item, 2, c);
        PyList_SET_ITEM(res, k, item);
    }
done:
    PyBuffer_Release(&v);
    return res;
}
