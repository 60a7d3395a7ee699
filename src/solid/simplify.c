/* Geometry-preserving simplification: collapse an edge v -> u only when every triangle
 * around v stays in its own original plane (within 1e-9 mm), keeps its orientation and
 * a minimum height, and the link condition holds. The surface as a point set does not
 * change; planar regions lose their interior grid vertices, straight feature lines
 * their intermediate vertices. Closedness, manifoldness and orientation are preserved. */
#include "migumi/solid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct ilist { uint32_t *a; uint32_t n, cap; } ilist;

static bool il_push(ilist *l, uint32_t x)
{
    if (l->n == l->cap) {
        uint32_t nc = l->cap ? l->cap * 2 : 8;
        uint32_t *na = realloc(l->a, nc * sizeof *na);
        if (!na)
            return false;
        l->a = na;
        l->cap = nc;
    }
    l->a[l->n++] = x;
    return true;
}

typedef struct simp {
    mg_mesh *m;
    double *pn;     /* per triangle: original plane normal (3) and offset (1) */
    bool *dead;     /* per triangle */
    bool *vdead;
    ilist *inc;     /* per vertex: incident triangles (may hold dead ones) */
    uint32_t *stamp;
    uint32_t cur;
    double tol, minh;
} simp;

static inline const double *VP(const simp *s, uint32_t v) { return s->m->v + 3 * (size_t)v; }

static void clean_inc(simp *s, uint32_t v)
{
    ilist *l = &s->inc[v];
    uint32_t k = 0;
    for (uint32_t i = 0; i < l->n; i++) {
        uint32_t t = l->a[i];
        if (s->dead[t])
            continue;
        const uint32_t *T = s->m->t + 3 * (size_t)t;
        if (T[0] != v && T[1] != v && T[2] != v)
            continue;
        l->a[k++] = t;
    }
    l->n = k;
}

static bool tri_ok(const simp *s, uint32_t t, const double *A, const double *B, const double *C)
{
    double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]}, w[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
    double e[3] = {C[0] - B[0], C[1] - B[1], C[2] - B[2]};
    double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    double cl = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    double L = fmax(sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]),
                    fmax(sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])));
    if (!(cl > s->minh * L))
        return false;
    const double *N = s->pn + 4 * (size_t)t;
    return (c[0] * N[0] + c[1] * N[1] + c[2] * N[2]) / cl > 1 - 1e-10;
}

static bool try_collapse(simp *s, uint32_t v, uint32_t u)
{
    mg_mesh *m = s->m;
    const double *U = VP(s, u);
    int shared = 0;
    uint32_t opp[2] = {0, 0};
    for (uint32_t i = 0; i < s->inc[v].n; i++) {
        uint32_t t = s->inc[v].a[i];
        const uint32_t *T = m->t + 3 * (size_t)t;
        if (T[0] == u || T[1] == u || T[2] == u) {
            if (shared >= 2)
                return false;
            opp[shared++] = T[0] != u && T[0] != v ? T[0] : T[1] != u && T[1] != v ? T[1] : T[2];
            continue;
        }
        const double *N = s->pn + 4 * (size_t)t;
        if (fabs(N[0] * U[0] + N[1] * U[1] + N[2] * U[2] - N[3]) > s->tol)
            return false;
        const double *P[3];
        for (int k = 0; k < 3; k++)
            P[k] = T[k] == v ? U : VP(s, T[k]);
        if (!tri_ok(s, t, P[0], P[1], P[2]))
            return false;
    }
    if (shared != 2 || opp[0] == opp[1])
        return false;
    /* link condition: common neighbours of u and v are exactly opp[0], opp[1] */
    s->cur++;
    if (s->cur == 0) {
        memset(s->stamp, 0, m->nv * sizeof *s->stamp);
        s->cur = 1;
    }
    for (uint32_t i = 0; i < s->inc[u].n; i++) {
        const uint32_t *T = m->t + 3 * (size_t)s->inc[u].a[i];
        for (int k = 0; k < 3; k++)
            s->stamp[T[k]] = s->cur;
    }
    int common = 0;
    uint32_t cur2 = s->cur; /* count each common neighbour once */
    for (uint32_t i = 0; i < s->inc[v].n; i++) {
        const uint32_t *T = m->t + 3 * (size_t)s->inc[v].a[i];
        for (int k = 0; k < 3; k++) {
            uint32_t w = T[k];
            if (w == u || w == v)
                continue;
            if (s->stamp[w] == cur2) {
                if (w != opp[0] && w != opp[1])
                    return false;
                s->stamp[w] = 0; /* counted */
                common++;
            }
        }
    }
    if (common != 2)
        return false;
    /* apply */
    for (uint32_t i = 0; i < s->inc[v].n; i++) {
        uint32_t t = s->inc[v].a[i];
        uint32_t *T = m->t + 3 * (size_t)t;
        if (T[0] == u || T[1] == u || T[2] == u) {
            s->dead[t] = true;
            continue;
        }
        for (int k = 0; k < 3; k++)
            if (T[k] == v)
                T[k] = u;
        if (!il_push(&s->inc[u], t))
            return false; /* allocation failure: the mesh stays valid (t holds u) */
    }
    s->inc[v].n = 0;
    s->vdead[v] = true;
    clean_inc(s, u);
    for (int k = 0; k < 2; k++)
        clean_inc(s, opp[k]);
    return true;
}

mg_status mg_mesh_simplify(mg_mesh *m, mg_error *err)
{
    simp s;
    memset(&s, 0, sizeof s);
    s.m = m;
    s.tol = 1e-9;
    s.minh = 2e-5;
    size_t nt = m->nt, nv = m->nv;
    s.pn = malloc((nt ? nt : 1) * 4 * sizeof *s.pn);
    s.dead = calloc(nt ? nt : 1, 1);
    s.vdead = calloc(nv ? nv : 1, 1);
    s.inc = calloc(nv ? nv : 1, sizeof *s.inc);
    s.stamp = calloc(nv ? nv : 1, sizeof *s.stamp);
    mg_status st = MG_OK;
    if (!s.pn || !s.dead || !s.vdead || !s.inc || !s.stamp)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (simplify)");
    for (size_t t = 0; st == MG_OK && t < nt; t++) {
        const double *A = m->v + 3 * (size_t)m->t[3 * t], *B = m->v + 3 * (size_t)m->t[3 * t + 1],
                     *C = m->v + 3 * (size_t)m->t[3 * t + 2];
        double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]}, w[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
        double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        double l = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        double *N = s.pn + 4 * t;
        if (l > 0) {
            N[0] = c[0] / l;
            N[1] = c[1] / l;
            N[2] = c[2] / l;
        } else {
            N[0] = N[1] = 0;
            N[2] = 1;
        }
        /* offset from the centroid (the most symmetric choice) */
        N[3] = (N[0] * (A[0] + B[0] + C[0]) + N[1] * (A[1] + B[1] + C[1]) + N[2] * (A[2] + B[2] + C[2])) / 3;
        for (int k = 0; k < 3; k++)
            if (!il_push(&s.inc[m->t[3 * t + (size_t)k]], (uint32_t)t))
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (simplify)");
    }
    /* passes with a growing cap on the target's degree keep the work linear */
    static const uint32_t caps[] = {12, 12, 48, 48, 1u << 30, 1u << 30};
    bool *dirty = malloc(nv ? nv : 1);
    uint32_t *mark = calloc(nv ? nv : 1, sizeof *mark), mk = 0;
    if (!dirty || !mark)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (simplify)");
    for (size_t pass = 0; st == MG_OK && pass < sizeof caps / sizeof caps[0]; pass++) {
        uint32_t cap = caps[pass];
        if (pass == 0 || caps[pass] != caps[pass - 1])
            memset(dirty, 1, nv);
        size_t done = 0;
        for (uint32_t v = 0; v < (uint32_t)nv; v++) {
            if (s.vdead[v] || !dirty[v])
                continue;
            dirty[v] = false;
            if (++mk == 0) {
                memset(mark, 0, nv * sizeof *mark);
                mk = 1;
            }
            /* candidate targets: the neighbours, lowest degree first */
            uint32_t cand[64], deg[64];
            uint32_t nc = 0;
            for (uint32_t i = 0; i < s.inc[v].n && nc < 64; i++) {
                const uint32_t *T = m->t + 3 * (size_t)s.inc[v].a[i];
                for (int k = 0; k < 3 && nc < 64; k++) {
                    uint32_t w = T[k];
                    if (w == v)
                        continue;
                    bool dup = mark[w] == mk;
                    mark[w] = mk;
                    if (!dup && s.inc[w].n <= cap) {
                        uint32_t q = nc++;
                        while (q > 0 && deg[q - 1] > s.inc[w].n) {
                            cand[q] = cand[q - 1];
                            deg[q] = deg[q - 1];
                            q--;
                        }
                        cand[q] = w;
                        deg[q] = s.inc[w].n;
                    }
                }
            }
            for (uint32_t q = 0; q < nc; q++)
                if (try_collapse(&s, v, cand[q])) {
                    done++;
                    for (uint32_t r = 0; r < nc; r++)
                        dirty[cand[r]] = true;
                    break;
                }
        }
        (void)done;
    }
    free(dirty);
    free(mark);
    if (st == MG_OK) {
        /* compact */
        uint32_t *remap = malloc((nv ? nv : 1) * sizeof *remap);
        if (!remap) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (simplify)");
        } else {
            for (size_t v = 0; v < nv; v++)
                remap[v] = UINT32_MAX;
            size_t k = 0;
            for (size_t t = 0; t < nt; t++) {
                if (s.dead[t])
                    continue;
                for (int q = 0; q < 3; q++)
                    m->t[3 * k + (size_t)q] = m->t[3 * t + (size_t)q];
                k++;
            }
            m->nt = k;
            size_t nvv = 0;
            for (size_t t = 0; t < m->nt; t++)
                for (int q = 0; q < 3; q++) {
                    uint32_t v = m->t[3 * t + (size_t)q];
                    if (remap[v] == UINT32_MAX) {
                        remap[v] = (uint32_t)nvv;
                        nvv++;
                    }
                }
            double *nvbuf = malloc((nvv ? nvv : 1) * 3 * sizeof *nvbuf);
            if (!nvbuf) {
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (simplify)");
            } else {
                for (size_t v = 0; v < nv; v++)
                    if (remap[v] != UINT32_MAX)
                        memcpy(nvbuf + 3 * (size_t)remap[v], m->v + 3 * v, 3 * sizeof *nvbuf);
                for (size_t t = 0; t < m->nt; t++)
                    for (int q = 0; q < 3; q++)
                        m->t[3 * t + (size_t)q] = remap[m->t[3 * t + (size_t)q]];
                free(m->v);
                m->v = nvbuf;
                m->nv = m->capv = nvv;
            }
            free(remap);
        }
    }
    for (size_t v = 0; s.inc && v < nv; v++)
        free(s.inc[v].a);
    free(s.inc);
    free(s.pn);
    free(s.dead);
    free(s.vdead);
    free(s.stamp);
    return st;
}
