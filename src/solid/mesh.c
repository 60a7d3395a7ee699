/* Feature-preserving surface extraction of one part on a regular grid.
 *
 * 1. The distance bound is sampled on grid points, with hierarchical culling: a box of
 *    points whose centre is farther from the surface than its half diagonal is filled
 *    with that value (only signs are used afterwards; the bound is 1-Lipschitz).
 * 2. Every grid edge whose end points differ in sign gets one vertex at the exact
 *    crossing (Illinois false position on the exact function) with its exact normal.
 * 3. In every cell the crossings are linked into loops on the cell's faces: on a face
 *    with two crossings the segment is unique; on an ambiguous face (four crossings) the
 *    exact value at the face centre decides (both cells see the same decision). Each
 *    loop is one surface patch; it gets one vertex at the minimiser of its QEF (exact
 *    normals, mass-point regularised, 3x3 symmetric eigen-solver) and is triangulated
 *    as a fan around it. The result is a closed, oriented 2-manifold by construction.
 * 4. Across cell faces, the edge between two crossings whose fans both have feature
 *    vertices (QEF rank >= 2) is flipped to join the feature vertices when that makes
 *    the triangles agree better with the exact normals: sharp edges become straight. */
#include "solid_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

void mg_mesh_init(mg_mesh *m) { memset(m, 0, sizeof *m); }

void mg_mesh_free(mg_mesh *m)
{
    free(m->v);
    free(m->t);
    memset(m, 0, sizeof *m);
}

/* ---- small growable arrays ---- */
typedef struct vec_u64 { uint64_t *a; size_t n, cap; bool bad; } vec_u64;
static void u64_push(vec_u64 *v, uint64_t x)
{
    if (v->n == v->cap) {
        size_t nc = v->cap ? v->cap * 2 : 256;
        uint64_t *na = realloc(v->a, nc * sizeof *na);
        if (!na) {
            v->bad = true;
            return;
        }
        v->a = na;
        v->cap = nc;
    }
    v->a[v->n++] = x;
}

typedef struct patch { mg_vec3 p; bool feature; } patch;
typedef struct slab_out {
    patch *pv; size_t npv, cappv;
    int64_t *tr; size_t ntr, captr; /* 3 per triangle: >= 0 crossing, < 0 -(local patch + 1) */
    bool bad;
    size_t features;
} slab_out;

static void slab_patch(slab_out *s, mg_vec3 p, bool feature)
{
    if (s->npv == s->cappv) {
        size_t nc = s->cappv ? s->cappv * 2 : 256;
        patch *na = realloc(s->pv, nc * sizeof *na);
        if (!na) {
            s->bad = true;
            return;
        }
        s->pv = na;
        s->cappv = nc;
    }
    s->pv[s->npv++] = (patch){p, feature};
}

static void slab_tri(slab_out *s, int64_t a, int64_t b, int64_t c)
{
    if (s->ntr + 3 > s->captr) {
        size_t nc = s->captr ? s->captr * 2 : 768;
        int64_t *na = realloc(s->tr, nc * sizeof *na);
        if (!na) {
            s->bad = true;
            return;
        }
        s->tr = na;
        s->captr = nc;
    }
    s->tr[s->ntr++] = a;
    s->tr[s->ntr++] = b;
    s->tr[s->ntr++] = c;
}

/* ---- vector helpers ---- */
static inline mg_vec3 v3(double x, double y, double z) { return (mg_vec3){x, y, z}; }
static inline mg_vec3 vadd(mg_vec3 a, mg_vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline mg_vec3 vsub(mg_vec3 a, mg_vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline mg_vec3 vscale(mg_vec3 a, double k) { return v3(a.x * k, a.y * k, a.z * k); }
static inline double vdot(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline mg_vec3 vcross(mg_vec3 a, mg_vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double vlen(mg_vec3 a) { return sqrt(vdot(a, a)); }

/* ---- symmetric 3x3 eigen-decomposition (cyclic Jacobi) ---- */
static void sym3_eigen(const double Ain[3][3], double w[3], double V[3][3])
{
    double A[3][3];
    memcpy(A, Ain, sizeof A);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            V[i][k] = i == k ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 32; sweep++) {
        double off = A[0][1] * A[0][1] + A[0][2] * A[0][2] + A[1][2] * A[1][2];
        double diag = A[0][0] * A[0][0] + A[1][1] * A[1][1] + A[2][2] * A[2][2];
        if (off <= 1e-30 * diag || off == 0)
            break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                if (A[p][q] == 0)
                    continue;
                double theta = (A[q][q] - A[p][p]) / (2 * A[p][q]);
                double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1));
                double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; k++) { /* A = J^T A J */
                    double akp = A[k][p], akq = A[k][q];
                    A[k][p] = c * akp - s * akq;
                    A[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = A[p][k], aqk = A[q][k];
                    A[p][k] = c * apk - s * aqk;
                    A[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = V[k][p], vkq = V[k][q];
                    V[k][p] = c * vkp - s * vkq;
                    V[k][q] = s * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < 3; i++)
        w[i] = A[i][i];
}

/* ---- the grid ---- */
typedef struct grid {
    const mg_eval_part *part;
    mg_vec3 o;
    double h;
    size_t nx, ny, nz;
    float *val;
} grid;

static inline size_t gidx(const grid *g, size_t i, size_t j, size_t k) { return i + g->nx * (j + g->ny * k); }
static inline mg_vec3 gpos(const grid *g, size_t i, size_t j, size_t k)
{
    return v3(g->o.x + (double)i * g->h, g->o.y + (double)j * g->h, g->o.z + (double)k * g->h);
}
static inline double fsdf(const grid *g, mg_vec3 p, mg_vec3 *n)
{
    return mg_eval_part_sdf_local(g->part, p, n);
}

static float clampf(double d)
{
    if (d > 1e30)
        return 1e30f;
    if (d < -1e30)
        return -1e30f;
    return (float)d;
}

static void cull_fill(grid *g, size_t i0, size_t i1, size_t j0, size_t j1, size_t k0, size_t k1)
{
    /* inclusive point ranges */
    size_t ni = i1 - i0 + 1, nj = j1 - j0 + 1, nk = k1 - k0 + 1;
    if (ni * nj * nk <= 8) {
        for (size_t k = k0; k <= k1; k++)
            for (size_t j = j0; j <= j1; j++)
                for (size_t i = i0; i <= i1; i++)
                    g->val[gidx(g, i, j, k)] = clampf(fsdf(g, gpos(g, i, j, k), NULL));
        return;
    }
    mg_vec3 c = v3(g->o.x + 0.5 * (double)(i0 + i1) * g->h, g->o.y + 0.5 * (double)(j0 + j1) * g->h,
                   g->o.z + 0.5 * (double)(k0 + k1) * g->h);
    double hd = 0.5 * g->h * sqrt((double)((ni - 1) * (ni - 1) + (nj - 1) * (nj - 1) + (nk - 1) * (nk - 1)));
    double f = fsdf(g, c, NULL);
    if (fabs(f) > hd * 1.0001 + 1e-9) {
        float v = clampf(f);
        for (size_t k = k0; k <= k1; k++)
            for (size_t j = j0; j <= j1; j++)
                for (size_t i = i0; i <= i1; i++)
                    g->val[gidx(g, i, j, k)] = v;
        return;
    }
    size_t im = ni > 1 ? i0 + ni / 2 : i0 + 1, jm = nj > 1 ? j0 + nj / 2 : j0 + 1,
           km = nk > 1 ? k0 + nk / 2 : k0 + 1;
    for (int b = 0; b < 8; b++) {
        size_t a0 = (b & 1) ? im : i0, a1 = (b & 1) ? i1 : im - 1;
        size_t b0 = (b & 2) ? jm : j0, b1 = (b & 2) ? j1 : jm - 1;
        size_t c0 = (b & 4) ? km : k0, c1 = (b & 4) ? k1 : km - 1;
        if (a0 > a1 || b0 > b1 || c0 > c1 || a1 > i1 || b1 > j1 || c1 > k1)
            continue;
        cull_fill(g, a0, a1, b0, b1, c0, c1);
    }
}

/* Exact crossing on segment p0 -> p1 (f0 and f1 of opposite inside-ness). */
static mg_vec3 find_crossing(const grid *g, mg_vec3 p0, mg_vec3 p1, double f0, double f1, mg_vec3 *n)
{
    bool in0 = f0 < 0;
    double a = 0, b = 1, fa = f0, fb = f1;
    if ((fa < 0) == (fb < 0) || !isfinite(fa) || !isfinite(fb)) {
        fa = in0 ? -1 : 1;
        fb = -fa;
    }
    mg_vec3 d = vsub(p1, p0);
    double len = vlen(d);
    double t = 0.5;
    int side = 0;
    for (int it = 0; it < 80; it++) {
        if (fb != fa)
            t = a - fa * (b - a) / (fb - fa);
        if (!(t > a && t < b) || it % 6 == 5)
            t = 0.5 * (a + b);
        double ft = fsdf(g, vadd(p0, vscale(d, t)), NULL);
        if (ft == 0 || (b - a) * len < 1e-11)
            break;
        if ((ft < 0) == (fa < 0)) {
            a = t;
            fa = ft;
            if (side == -1)
                fb *= 0.5;
            side = -1;
        } else {
            b = t;
            fb = ft;
            if (side == 1)
                fa *= 0.5;
            side = 1;
        }
        if (fabs(ft) < 1e-13)
            break;
    }
    mg_vec3 p = vadd(p0, vscale(d, t));
    /* the normal just off the surface on the outside, where the closest point is unique */
    double tout = in0 ? t + 1e-4 : t - 1e-4;
    mg_vec3 nn = {0, 0, 1};
    fsdf(g, vadd(p0, vscale(d, tout)), &nn);
    double l = vlen(nn);
    *n = l > 0 ? vscale(nn, 1 / l) : v3(0, 0, 1);
    return p;
}

/* corner c (0..7) -> offsets */
static const int CO[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                             {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
/* faces: corners counter-clockwise about the outward normal */
static const int FACE[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                               {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

static int local_edge(int a, int b)
{
    int lo = a < b ? a : b, x = a ^ b;
    int dir = x == 1 ? 0 : x == 2 ? 1 : 2;
    return lo * 3 + dir;
}

typedef struct ctx {
    grid g;
    uint64_t *eid; /* sorted global edge ids with a crossing */
    size_t ncross;
    mg_vec3 *cp, *cn; /* crossing points and normals */
} ctx;

static long find_edge(const ctx *c, uint64_t id)
{
    size_t lo = 0, hi = c->ncross;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (c->eid[mid] < id)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < c->ncross && c->eid[lo] == id ? (long)lo : -1;
}

/* Solve a small k x k system (k <= 3) by Gaussian elimination with pivoting. */
static bool solve_small(double M[3][3], double r[3], int k, double x[3])
{
    for (int c = 0; c < k; c++) {
        int piv = c;
        for (int i = c + 1; i < k; i++)
            if (fabs(M[i][c]) > fabs(M[piv][c]))
                piv = i;
        if (fabs(M[piv][c]) < 1e-14)
            return false;
        if (piv != c) {
            for (int q = 0; q < k; q++) {
                double t = M[c][q];
                M[c][q] = M[piv][q];
                M[piv][q] = t;
            }
            double t = r[c];
            r[c] = r[piv];
            r[piv] = t;
        }
        for (int i = c + 1; i < k; i++) {
            double f = M[i][c] / M[c][c];
            for (int q = c; q < k; q++)
                M[i][q] -= f * M[c][q];
            r[i] -= f * r[c];
        }
    }
    for (int c = k - 1; c >= 0; c--) {
        double v = r[c];
        for (int q = c + 1; q < k; q++)
            v -= M[c][q] * x[q];
        x[c] = v / M[c][c];
    }
    return true;
}

/* Patch vertex: planes seen by two or more crossings (same normal, same offset) are hard
 * constraints, so vertices on planar faces stay exactly on them; the remaining degrees of
 * freedom minimise the QEF of all crossings (eigen-truncated, relative to the point
 * nearest the mass point). */
static mg_vec3 qef_vertex(const ctx *c, const long *idx, int m, mg_vec3 cell_c, bool *feature)
{
    const grid *g = &c->g;
    mg_vec3 mp = {0, 0, 0};
    for (int i = 0; i < m; i++)
        mp = vadd(mp, c->cp[idx[i]]);
    mp = vscale(mp, 1.0 / m);
    /* planes */
    mg_vec3 pn[3];
    double pd[3];
    int k = 0;
    for (int i = 0; i < m && k < 3; i++) {
        mg_vec3 ni = c->cn[idx[i]];
        double di = vdot(ni, c->cp[idx[i]]);
        int same = 0;
        for (int q = 0; q < m; q++)
            if (q != i && vdot(c->cn[idx[q]], ni) > 1 - 1e-12 && fabs(vdot(ni, c->cp[idx[q]]) - di) < 1e-9 * g->h)
                same++;
        if (!same)
            continue;
        bool dup = false;
        for (int e = 0; e < k; e++)
            if (fabs(vdot(pn[e], ni)) > 1 - 1e-6)
                dup = true; /* the same plane, or a parallel one: keep the first */
        if (dup)
            continue;
        /* independent of the planes so far */
        mg_vec3 r = ni;
        for (int e = 0; e < k; e++)
            r = vsub(r, vscale(pn[e], vdot(r, pn[e])));
        if (k == 2 && vlen(r) < 1e-3)
            continue;
        pn[k] = ni;
        pd[k] = di;
        k++;
    }
    mg_vec3 xp = mp;
    double P[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    if (k > 0) {
        double M[3][3], r[3], al[3] = {0, 0, 0};
        for (int a = 0; a < k; a++) {
            for (int b = 0; b < k; b++)
                M[a][b] = vdot(pn[a], pn[b]);
            r[a] = pd[a] - vdot(pn[a], mp);
        }
        double M2[3][3];
        memcpy(M2, M, sizeof M);
        if (!solve_small(M2, r, k, al)) {
            k = 0;
        } else {
            for (int a = 0; a < k; a++)
                xp = vadd(xp, vscale(pn[a], al[a]));
            /* projector onto the null space: I - N (N^T N)^-1 N^T, column by column */
            for (int col = 0; col < 3; col++) {
                double e[3] = {col == 0, col == 1, col == 2};
                double rr[3], be[3] = {0, 0, 0};
                for (int a = 0; a < k; a++)
                    rr[a] = pn[a].x * e[0] + pn[a].y * e[1] + pn[a].z * e[2];
                memcpy(M2, M, sizeof M);
                solve_small(M2, rr, k, be);
                mg_vec3 v = v3(e[0], e[1], e[2]);
                for (int a = 0; a < k; a++)
                    v = vsub(v, vscale(pn[a], be[a]));
                P[0][col] = v.x;
                P[1][col] = v.y;
                P[2][col] = v.z;
            }
        }
    }
    /* QEF in the free directions */
    double A[3][3] = {{0}}, b[3] = {0, 0, 0};
    for (int i = 0; i < m; i++) {
        mg_vec3 n = c->cn[idx[i]];
        mg_vec3 pn3 = v3(P[0][0] * n.x + P[0][1] * n.y + P[0][2] * n.z, P[1][0] * n.x + P[1][1] * n.y + P[1][2] * n.z,
                         P[2][0] * n.x + P[2][1] * n.y + P[2][2] * n.z);
        double nn[3] = {pn3.x, pn3.y, pn3.z};
        double d = vdot(n, vsub(c->cp[idx[i]], xp));
        for (int r = 0; r < 3; r++) {
            b[r] += nn[r] * d;
            for (int q = 0; q < 3; q++)
                A[r][q] += nn[r] * nn[q];
        }
    }
    double w[3], V[3][3];
    sym3_eigen(A, w, V);
    int ord[3] = {0, 1, 2};
    for (int i = 0; i < 3; i++)
        for (int q = i + 1; q < 3; q++)
            if (w[ord[q]] > w[ord[i]]) {
                int t = ord[i];
                ord[i] = ord[q];
                ord[q] = t;
            }
    double scale = 0;
    for (int i = 0; i < m; i++)
        scale += 1;
    int rank = 0;
    for (int i = 0; i < 3; i++)
        if (w[ord[i]] > 0.02 * scale / m * (m > 0) && w[ord[i]] > 0.02 * w[ord[0]])
            rank++;
    double lim = 1.0 * g->h;
    for (; rank >= 0; rank--) {
        if (k + rank < 2 && rank > 0)
            break; /* smooth: handled below */
        mg_vec3 x = xp;
        for (int i = 0; i < rank; i++) {
            int e = ord[i];
            mg_vec3 ve = v3(V[0][e], V[1][e], V[2][e]);
            x = vadd(x, vscale(ve, (ve.x * b[0] + ve.y * b[1] + ve.z * b[2]) / w[e]));
        }
        if (k + rank < 2)
            break;
        mg_vec3 dc = vsub(x, cell_c);
        if (fabs(dc.x) > lim || fabs(dc.y) > lim || fabs(dc.z) > lim)
            continue;
        double fx = fsdf(g, x, NULL);
        if (fabs(fx) > 0.05 * g->h)
            continue;
        *feature = true;
        return x;
    }
    *feature = false;
    if (k >= 1) {
        /* on a plane: stay on it, at the point nearest the mass point */
        mg_vec3 dc = vsub(xp, cell_c);
        if (fabs(dc.x) <= lim && fabs(dc.y) <= lim && fabs(dc.z) <= lim)
            return xp;
    }
    /* smooth: the mass point moved along the dominant normal, then onto the surface */
    mg_vec3 x = mp;
    {
        double A0[3][3] = {{0}}, b0[3] = {0, 0, 0};
        for (int i = 0; i < m; i++) {
            mg_vec3 n = c->cn[idx[i]];
            double nn[3] = {n.x, n.y, n.z};
            double d = vdot(n, vsub(c->cp[idx[i]], mp));
            for (int r = 0; r < 3; r++) {
                b0[r] += nn[r] * d;
                for (int q = 0; q < 3; q++)
                    A0[r][q] += nn[r] * nn[q];
            }
        }
        double w0[3], V0[3][3];
        sym3_eigen(A0, w0, V0);
        int e = 0;
        for (int i = 1; i < 3; i++)
            if (w0[i] > w0[e])
                e = i;
        if (w0[e] > 0) {
            mg_vec3 ve = v3(V0[0][e], V0[1][e], V0[2][e]);
            x = vadd(x, vscale(ve, (ve.x * b0[0] + ve.y * b0[1] + ve.z * b0[2]) / w0[e]));
        }
    }
    for (int it = 0; it < 4; it++) {
        mg_vec3 n;
        double f = fsdf(g, x, &n);
        if (fabs(f) < 1e-12)
            break;
        double nl = vlen(n);
        if (nl == 0)
            break;
        x = vsub(x, vscale(n, f / nl));
    }
    if (vlen(vsub(x, mp)) > g->h)
        x = mp;
    return x;
}

static void do_cell(const ctx *c, size_t i, size_t j, size_t k, slab_out *out)
{
    const grid *g = &c->g;
    bool in[8];
    int nin = 0;
    size_t pidx[8];
    for (int q = 0; q < 8; q++) {
        pidx[q] = gidx(g, i + (size_t)CO[q][0], j + (size_t)CO[q][1], k + (size_t)CO[q][2]);
        in[q] = g->val[pidx[q]] < 0;
        nin += in[q];
    }
    if (nin == 0 || nin == 8)
        return;
    int next[24];
    for (int e = 0; e < 24; e++)
        next[e] = -1;
    for (int f = 0; f < 6; f++) {
        int ce[4], ent[4], m = 0;
        for (int q = 0; q < 4; q++) {
            int a = FACE[f][q], b = FACE[f][(q + 1) % 4];
            if (in[a] != in[b]) {
                ce[m] = local_edge(a, b);
                ent[m] = !in[a] && in[b];
                m++;
            }
        }
        if (m == 0)
            continue;
        bool join = false;
        if (m == 4) {
            int lo = FACE[f][0];
            for (int q = 1; q < 4; q++)
                if (FACE[f][q] < lo)
                    lo = FACE[f][q];
            /* face centre: min corner + half a cell along the two in-face axes */
            int axes = (FACE[f][0] | FACE[f][1] | FACE[f][2] | FACE[f][3]) ^
                       (FACE[f][0] & FACE[f][1] & FACE[f][2] & FACE[f][3]);
            mg_vec3 p = gpos(g, i + (size_t)CO[lo][0], j + (size_t)CO[lo][1], k + (size_t)CO[lo][2]);
            if (axes & 1)
                p.x += 0.5 * g->h;
            if (axes & 2)
                p.y += 0.5 * g->h;
            if (axes & 4)
                p.z += 0.5 * g->h;
            join = fsdf(g, p, NULL) < 0;
        }
        for (int q = 0; q < m; q++)
            if (ent[q])
                next[ce[q]] = ce[join ? (q + m - 1) % m : (q + 1) % m];
    }
    bool seen[24] = {false};
    for (int e0 = 0; e0 < 24; e0++) {
        if (next[e0] < 0 || seen[e0])
            continue;
        long idx[16];
        int m = 0;
        int e = e0;
        bool ok = true;
        while (!seen[e]) {
            seen[e] = true;
            int base = e / 3, dir = e % 3;
            uint64_t gid = (uint64_t)pidx[base] * 3u + (uint64_t)dir;
            long ci = find_edge(c, gid);
            if (ci < 0 || m >= 16 || next[e] < 0) {
                ok = false;
                break;
            }
            idx[m++] = ci;
            e = next[e];
        }
        if (!ok || e != e0 || m < 3) {
            out->bad = true;
            return;
        }
        /* a planar patch (one plane, one normal) is a convex polygon: triangulate it
         * without an extra vertex */
        bool planar = true;
        mg_vec3 n0 = c->cn[idx[0]], p0 = c->cp[idx[0]];
        for (int q = 1; q < m && planar; q++) {
            planar = vdot(c->cn[idx[q]], n0) > 1 - 1e-12 &&
                     fabs(vdot(vsub(c->cp[idx[q]], p0), n0)) < 1e-10 * g->h;
        }
        if (planar) {
            for (int q = 1; q + 1 < m; q++)
                slab_tri(out, idx[0], idx[q], idx[q + 1]);
            continue;
        }
        mg_vec3 cc = v3(g->o.x + ((double)i + 0.5) * g->h, g->o.y + ((double)j + 0.5) * g->h,
                        g->o.z + ((double)k + 0.5) * g->h);
        bool feat = false;
        mg_vec3 p = qef_vertex(c, idx, m, cc, &feat);
        slab_patch(out, p, feat);
        if (feat)
            out->features++;
        int64_t pv = -(int64_t)out->npv; /* -(local index + 1) */
        for (int q = 0; q < m; q++)
            slab_tri(out, pv, idx[q], idx[(q + 1) % m]);
    }
}

typedef struct erec { uint64_t key; uint32_t tri; } erec;
static int erec_cmp(const void *a, const void *b)
{
    const erec *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->tri < y->tri ? -1 : x->tri > y->tri;
}
typedef struct flip { uint64_t pq; uint32_t t1, t2; } flip;
static int flip_cmp(const void *a, const void *b)
{
    const flip *x = a, *y = b;
    if (x->pq != y->pq)
        return x->pq < y->pq ? -1 : 1;
    return x->t1 < y->t1 ? -1 : x->t1 > y->t1;
}

static double tri_quality(const double *V, uint32_t a, uint32_t b, uint32_t cc, mg_vec3 n)
{
    mg_vec3 A = v3(V[3 * a], V[3 * a + 1], V[3 * a + 2]);
    mg_vec3 B = v3(V[3 * b], V[3 * b + 1], V[3 * b + 2]);
    mg_vec3 C = v3(V[3 * cc], V[3 * cc + 1], V[3 * cc + 2]);
    mg_vec3 x = vcross(vsub(B, A), vsub(C, A));
    double l = vlen(x);
    if (l < 1e-18)
        return -2;
    return vdot(x, n) / l;
}

static mg_status mesh_build(const mg_eval_part *part, const mg_mesh_opts *o, mg_mesh *out,
                            mg_mesh_stats *stats, mg_error *err)
{
    mg_mesh_init(out);
    ctx c;
    memset(&c, 0, sizeof c);
    grid *g = &c.g;
    g->part = part;
    mg_vec3 lo = part->lo, hi = part->hi;
    mg_vec3 ext = vsub(hi, lo);
    double L = fmax(ext.x, fmax(ext.y, ext.z));
    if (!(L > 0) || !isfinite(L))
        return mg_fail(err, MG_ERR_INPUT, NULL, part->src->line, part->src->col,
                       "part %s: empty or unbounded stock", part->src->name);
    int maxc = o && o->max_cells > 0 ? o->max_cells : 400;
    double h;
    if (o && o->cell > 0) {
        h = o->cell;
    } else if (o && o->resolution > 0) {
        h = L / o->resolution;
    } else {
        double tol = o && o->tolerance > 0 ? o->tolerance : 0.01;
        double R = mg_eval_part_min_arc_radius(part);
        if (isfinite(R) && R > 0)
            h = sqrt(8 * R * tol) / 1.5;
        else
            h = L / 128; /* corners cut by rejected QEFs cost volume: 1/64 left up to 0.1 % */
        h = fmin(h, L / 32);
    }
    if (h < L / maxc)
        h = L / maxc;
    if (h < L / 4)
        ; /* ok */
    else
        h = L / 4;
    const double jitter = 0.2718281828459045;
    g->h = h;
    g->o = v3(lo.x - h * (1 + jitter), lo.y - h * (1 + 0.5 * jitter), lo.z - h * (1 + 0.3 * jitter));
    g->nx = (size_t)ceil((hi.x - g->o.x) / h) + 2;
    g->ny = (size_t)ceil((hi.y - g->o.y) / h) + 2;
    g->nz = (size_t)ceil((hi.z - g->o.z) / h) + 2;
    size_t np = g->nx * g->ny * g->nz;
    if (np > (size_t)300000000)
        return mg_fail(err, MG_ERR_UNSUPPORTED, NULL, 0, 0, "mesh grid too large (%zu points)", np);
    g->val = malloc(np * sizeof *g->val);
    if (!g->val)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (mesh grid)");

    /* 1. sample with culling: blocks of 16 points */
    const size_t B = 16;
    size_t bx = (g->nx + B - 1) / B, by = (g->ny + B - 1) / B, bz = (g->nz + B - 1) / B;
    long nb = (long)(bx * by * bz);
#pragma omp parallel for schedule(dynamic, 1)
    for (long b = 0; b < nb; b++) {
        size_t ub = (size_t)b;
        size_t ii = ub % bx, jj = (ub / bx) % by, kk = ub / (bx * by);
        size_t i0 = ii * B, j0 = jj * B, k0 = kk * B;
        size_t i1 = i0 + B - 1 < g->nx - 1 ? i0 + B - 1 : g->nx - 1;
        size_t j1 = j0 + B - 1 < g->ny - 1 ? j0 + B - 1 : g->ny - 1;
        size_t k1 = k0 + B - 1 < g->nz - 1 ? k0 + B - 1 : g->nz - 1;
        cull_fill(g, i0, i1, j0, j1, k0, k1);
    }

    /* 2. crossings (edge ids in increasing order: slab by slab) */
    long nzl = (long)g->nz;
    vec_u64 *sl = calloc(g->nz, sizeof *sl);
    if (!sl) {
        free(g->val);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (long kk = 0; kk < nzl; kk++) {
        size_t k = (size_t)kk;
        for (size_t j = 0; j < g->ny; j++)
            for (size_t i = 0; i < g->nx; i++) {
                size_t p = gidx(g, i, j, k);
                bool ip = g->val[p] < 0;
                if (i + 1 < g->nx && (g->val[p + 1] < 0) != ip)
                    u64_push(&sl[k], (uint64_t)p * 3u);
                if (j + 1 < g->ny && (g->val[p + g->nx] < 0) != ip)
                    u64_push(&sl[k], (uint64_t)p * 3u + 1u);
                if (k + 1 < g->nz && (g->val[p + g->nx * g->ny] < 0) != ip)
                    u64_push(&sl[k], (uint64_t)p * 3u + 2u);
            }
    }
    size_t total = 0;
    bool bad = false;
    for (size_t k = 0; k < g->nz; k++) {
        total += sl[k].n;
        bad |= sl[k].bad;
    }
    c.eid = malloc((total ? total : 1) * sizeof *c.eid);
    c.cp = malloc((total ? total : 1) * sizeof *c.cp);
    c.cn = malloc((total ? total : 1) * sizeof *c.cn);
    if (bad || !c.eid || !c.cp || !c.cn) {
        for (size_t k = 0; k < g->nz; k++)
            free(sl[k].a);
        free(sl);
        free(c.eid);
        free(c.cp);
        free(c.cn);
        free(g->val);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t k = 0; k < g->nz; k++) {
        if (sl[k].n)
            memcpy(c.eid + c.ncross, sl[k].a, sl[k].n * sizeof *c.eid);
        c.ncross += sl[k].n;
        free(sl[k].a);
    }
    free(sl);
    long ncl = (long)c.ncross;
#pragma omp parallel for schedule(dynamic, 256)
    for (long e = 0; e < ncl; e++) {
        uint64_t id = c.eid[e];
        size_t p = (size_t)(id / 3u);
        int dir = (int)(id % 3u);
        size_t i = p % g->nx, j = (p / g->nx) % g->ny, k = p / (g->nx * g->ny);
        size_t q = p + (dir == 0 ? 1 : dir == 1 ? g->nx : g->nx * g->ny);
        mg_vec3 p0 = gpos(g, i, j, k);
        mg_vec3 p1 = gpos(g, i + (dir == 0), j + (dir == 1), k + (dir == 2));
        c.cp[e] = find_crossing(g, p0, p1, g->val[p], g->val[q], &c.cn[e]);
    }

    /* 3. cells */
    long ncz = (long)g->nz - 1;
    slab_out *so = calloc(g->nz, sizeof *so);
    if (!so) {
        free(c.eid);
        free(c.cp);
        free(c.cn);
        free(g->val);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (long kk = 0; kk < ncz; kk++)
        for (size_t j = 0; j + 1 < g->ny; j++)
            for (size_t i = 0; i + 1 < g->nx; i++)
                do_cell(&c, i, j, (size_t)kk, &so[kk]);
    free(g->val);
    g->val = NULL;

    size_t npatch = 0, ntri = 0, nfeat = 0;
    for (long k = 0; k < ncz; k++) {
        bad |= so[k].bad;
        npatch += so[k].npv;
        ntri += so[k].ntr / 3;
        nfeat += so[k].features;
    }
    size_t nv = c.ncross + npatch;
    mg_status st = MG_OK;
    if (bad) {
        st = mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0, "mesher: cell topology failed");
    } else if (nv >= UINT32_MAX || ntri * 3 >= UINT32_MAX) {
        st = mg_fail(err, MG_ERR_UNSUPPORTED, NULL, 0, 0, "mesh too large");
    } else {
        out->v = malloc((nv ? nv : 1) * 3 * sizeof *out->v);
        out->t = malloc((ntri ? ntri : 1) * 3 * sizeof *out->t);
        if (!out->v || !out->t)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    bool *feat = NULL;
    if (st == MG_OK) {
        feat = calloc(nv ? nv : 1, sizeof *feat);
        if (!feat)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    if (st == MG_OK) {
        out->nv = out->capv = nv;
        out->nt = out->capt = ntri;
        for (size_t e = 0; e < c.ncross; e++) {
            out->v[3 * e] = c.cp[e].x;
            out->v[3 * e + 1] = c.cp[e].y;
            out->v[3 * e + 2] = c.cp[e].z;
        }
        size_t pbase = c.ncross, tb = 0;
        for (long k = 0; k < ncz; k++) {
            for (size_t q = 0; q < so[k].npv; q++) {
                size_t vi = pbase + q;
                out->v[3 * vi] = so[k].pv[q].p.x;
                out->v[3 * vi + 1] = so[k].pv[q].p.y;
                out->v[3 * vi + 2] = so[k].pv[q].p.z;
                feat[vi] = so[k].pv[q].feature;
            }
            for (size_t q = 0; q < so[k].ntr; q++) {
                int64_t r = so[k].tr[q];
                out->t[tb++] = (uint32_t)(r >= 0 ? (size_t)r : pbase + (size_t)(-r - 1));
            }
            pbase += so[k].npv;
        }
    }
    for (long k = 0; k < ncz; k++) {
        free(so[k].pv);
        free(so[k].tr);
    }
    free(so);

    /* 4. flips across sharp features */
    size_t nflips = 0;
    if (st == MG_OK && ntri > 0) {
        erec *rec = malloc(ntri * sizeof *rec);
        flip *fl = malloc((ntri / 2 + 1) * sizeof *fl);
        if (!rec || !fl) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        } else {
            for (size_t t = 0; t < ntri; t++) {
                uint64_t a = out->t[3 * t + 1], b = out->t[3 * t + 2];
                uint64_t x = a < b ? a : b, y = a < b ? b : a;
                rec[t] = (erec){x * (uint64_t)nv + y, (uint32_t)t};
            }
            qsort(rec, ntri, sizeof *rec, erec_cmp);
            size_t nfl = 0;
            for (size_t r = 0; r + 1 < ntri; r++) {
                if (rec[r].key != rec[r + 1].key)
                    continue;
                uint32_t t1 = rec[r].tri, t2 = rec[r + 1].tri;
                r++;
                uint32_t P = out->t[3 * t1], a = out->t[3 * t1 + 1], b = out->t[3 * t1 + 2];
                uint32_t Q = out->t[3 * t2];
                if (!feat[P] || !feat[Q] || P == Q || out->t[3 * t2 + 1] != b || out->t[3 * t2 + 2] != a)
                    continue;
                mg_vec3 na = c.cn[a], nbv = c.cn[b];
                double q0 = fmin(fmin(tri_quality(out->v, P, a, b, na), tri_quality(out->v, P, a, b, nbv)),
                                 fmin(tri_quality(out->v, Q, b, a, na), tri_quality(out->v, Q, b, a, nbv)));
                double q1 = fmin(tri_quality(out->v, P, a, Q, na), tri_quality(out->v, Q, b, P, nbv));
                if (!(q1 > q0 + 1e-9) || !(q1 > 0.3))
                    continue;
                uint64_t x = P < Q ? P : Q, y = P < Q ? Q : P;
                fl[nfl++] = (flip){x * (uint64_t)nv + y, t1, t2};
            }
            qsort(fl, nfl, sizeof *fl, flip_cmp);
            for (size_t f = 0; f < nfl; f++) {
                if (f > 0 && fl[f].pq == fl[f - 1].pq)
                    continue;
                uint32_t t1 = fl[f].t1, t2 = fl[f].t2;
                uint32_t P = out->t[3 * t1], a = out->t[3 * t1 + 1], b = out->t[3 * t1 + 2];
                uint32_t Q = out->t[3 * t2];
                out->t[3 * t1] = P;
                out->t[3 * t1 + 1] = a;
                out->t[3 * t1 + 2] = Q;
                out->t[3 * t2] = Q;
                out->t[3 * t2 + 1] = b;
                out->t[3 * t2 + 2] = P;
                nflips++;
            }
        }
        free(rec);
        free(fl);
    }
    free(feat);
    free(c.eid);
    free(c.cp);
    free(c.cn);
    if (st != MG_OK) {
        mg_mesh_free(out);
        return st;
    }
    if (stats) {
        stats->cell = h;
        stats->crossings = c.ncross;
        stats->patches = npatch;
        stats->features = nfeat;
        stats->flips = nflips;
    }
    return MG_OK;
}

const char *mg_mesh_method_name(mg_mesh_method m)
{
    switch (m) {
    case MG_MESH_GRID: return "grid";
    case MG_MESH_LAYERS: return "layers";
    case MG_MESH_FACES: return "faces";
    default: return "auto";
    }
}

/* One exact mesher; *done when it produced a valid mesh (out is empty otherwise). */
static mg_status try_exact(const mg_eval_part *p, mg_mesh_method which, double tol, mg_mesh *out, bool *done,
                           mg_error *err)
{
    mg_status st = which == MG_MESH_LAYERS ? solid_layers_mesh(p, tol, out, done, err)
                                           : solid_faces_mesh(p, tol, out, done, err);
    if (st == MG_OK && *done) {
        mg_mesh_check chk;
        mg_mesh_validate(out, &chk);
        *done = chk.ok;
    }
    if (!*done) {
        mg_mesh_free(out);
        mg_mesh_init(out);
    }
    return st;
}

mg_status mg_eval_part_mesh(const mg_eval_part *p, const mg_mesh_opts *o, mg_mesh *out,
                             mg_mesh_stats *stats, mg_error *err)
{
    mg_mesh_method method = o ? o->method : MG_MESH_AUTO;
    double tol = o && o->tolerance > 0 ? o->tolerance : 0.01;
    mg_status st = MG_OK;
    mg_mesh_init(out);
    bool done = false;
    mg_mesh_method used = MG_MESH_GRID;
    mg_vec3 axis;
    if (method == MG_MESH_LAYERS || (method == MG_MESH_AUTO && solid_layers_axis(p, &axis))) {
        st = try_exact(p, MG_MESH_LAYERS, tol, out, &done, err);
        used = MG_MESH_LAYERS;
        if (st == MG_OK && !done && method == MG_MESH_LAYERS)
            st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "part '%s' is not a stack of extrusions along one axis",
                         p->src->name);
    }
    /* The face mesher's chords lie on one angular grid per circle: where chords of two
     * tangent arcs happen to touch, the polyhedral model is not manifold. A finer grid
     * (still within the tolerance) moves them apart. */
    static const double retry[3] = {1, 0.9, 0.8};
    for (int k = 0; k < 3 && st == MG_OK && !done && (method == MG_MESH_FACES || method == MG_MESH_AUTO); k++) {
        st = try_exact(p, MG_MESH_FACES, tol * retry[k], out, &done, err);
        used = MG_MESH_FACES;
    }
    if (st == MG_OK && !done && method == MG_MESH_FACES)
        st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "part '%s': the exact face mesher failed", p->src->name);
    if (st == MG_OK && done && stats) {
        memset(stats, 0, sizeof *stats);
        stats->method = used;
    }
    if (st == MG_OK && !done) {
        st = mesh_build(p, o, out, stats, err);
        if (stats)
            stats->method = MG_MESH_GRID;
    }
    if (st == MG_OK && !(o && o->keep_grid))
        st = mg_mesh_simplify(out, err);
    if (st != MG_OK) {
        mg_mesh_free(out);
        return st;
    }
    if (!mg_xform_is_identity(&p->place, 0)) {
        for (size_t i = 0; i < out->nv; i++) {
            mg_vec3 w = mg_xform_apply(&p->place, v3(out->v[3 * i], out->v[3 * i + 1], out->v[3 * i + 2]));
            out->v[3 * i] = w.x;
            out->v[3 * i + 1] = w.y;
            out->v[3 * i + 2] = w.z;
        }
    }
    return MG_OK;
}

static size_t comp_root(size_t *par, size_t x)
{
    while (par[x] != x)
        x = par[x] = par[par[x]];
    return x;
}

size_t mg_mesh_components(const mg_mesh *m)
{
    size_t *par = malloc((m->nv ? m->nv : 1) * sizeof *par);
    bool *used = calloc(m->nv ? m->nv : 1, sizeof *used);
    size_t n = 0;
    if (par && used) {
        for (size_t i = 0; i < m->nv; i++)
            par[i] = i;
        for (size_t t = 0; t < m->nt; t++) {
            size_t a = comp_root(par, m->t[3 * t]);
            for (int k = 1; k < 3; k++) {
                size_t b = comp_root(par, m->t[3 * t + k]);
                par[a > b ? a : b] = a > b ? b : a;
                a = a > b ? b : a;
            }
            used[m->t[3 * t]] = true;
        }
        for (size_t i = 0; i < m->nv; i++)
            n += used[i] && comp_root(par, i) == i;
    }
    free(par);
    free(used);
    return n;
}
