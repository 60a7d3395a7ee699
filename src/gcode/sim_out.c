/* Outputs of a simulation: a closed mesh from the Z dexels and a deviation picture. */
#include "gc_internal.h"

#include "migumi/render.h"
#include "migumi/solid.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ---- mesh ----
 * Each Z dexel is a column of its cell's square between its intervals' ends: squares on
 * top and bottom, and walls between neighbouring columns where their intervals differ.
 * Vertices sit on the grid's corner lines, at every interval end of the (up to) four
 * columns around the line, and every wall is triangulated through all of them, so no
 * vertex lies inside another triangle's edge: the surface is closed. */

typedef struct mesher {
    const mg_sim *s;
    mg_mesh *m;
    size_t *off;        /* corner line L: its heights at z[off[L] .. off[L + 1]) */
    double *z;
    bool failed;
} mesher;

static const gc_ray *column(const mg_sim *s, int i, int j)
{
    if (i < 0 || j < 0 || i >= s->n[0] || j >= s->n[1])
        return NULL;
    return &s->rays[2][gc_ray_index(s, 2, i, j)];
}

static size_t corner(const mg_sim *s, int ci, int cj) { return (size_t)cj * (size_t)(s->n[0] + 1) + (size_t)ci; }

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static bool build_corners(mesher *M)
{
    const mg_sim *s = M->s;
    size_t nc = (size_t)(s->n[0] + 1) * (size_t)(s->n[1] + 1), total = 0;
    M->off = calloc(nc + 1, sizeof *M->off);
    if (!M->off)
        return false;
    for (int pass = 0; pass < 2; pass++) {
        for (int cj = 0; cj <= s->n[1]; cj++)
            for (int ci = 0; ci <= s->n[0]; ci++) {
                size_t L = corner(s, ci, cj), n = 0, base = pass ? M->off[L] : 0;
                for (int q = 0; q < 4; q++) {
                    const gc_ray *r = column(s, ci - 1 + (q & 1), cj - 1 + (q >> 1));
                    for (int e = 0; r && e < 2 * r->n; e++) {
                        if (pass)
                            M->z[base + n] = r->iv[e];
                        n++;
                    }
                }
                if (pass == 0) {
                    M->off[L + 1] = n;
                } else {
                    qsort(M->z + base, n, sizeof *M->z, cmp_double);
                    size_t u = 0;
                    for (size_t k = 0; k < n; k++)
                        if (u == 0 || M->z[base + k] != M->z[base + u - 1])
                            M->z[base + u++] = M->z[base + k];
                    for (size_t k = u; k < n; k++)
                        M->z[base + k] = NAN; /* unused slots */
                }
            }
        if (pass == 0) {
            for (size_t L = 0; L < nc; L++)
                M->off[L + 1] += M->off[L];
            total = M->off[nc];
            M->z = malloc((total + 1) * sizeof *M->z);
            if (!M->z)
                return false;
        }
    }
    return true;
}

/* Vertex index of height z on corner line L (z is one of its heights). */
static uint32_t vid(const mesher *M, size_t L, double z)
{
    size_t lo = M->off[L], hi = M->off[L + 1];
    while (hi > lo && isnan(M->z[hi - 1]))
        hi--;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (M->z[mid] <= z)
            lo = mid;
        else
            hi = mid;
    }
    return (uint32_t)lo;
}

static void tri(mesher *M, uint32_t a, uint32_t b, uint32_t c)
{
    mg_mesh *m = M->m;
    if (m->nt == m->capt) {
        size_t cap = m->capt ? 2 * m->capt : 4096;
        uint32_t *t = realloc(m->t, cap * 3 * sizeof *t);
        if (!t) {
            M->failed = true;
            return;
        }
        m->t = t;
        m->capt = cap;
    }
    m->t[3 * m->nt] = a, m->t[3 * m->nt + 1] = b, m->t[3 * m->nt + 2] = c;
    m->nt++;
}

/* The wall piece [z0, z1] between corner lines P and Q, (P0, Q0, Q1) facing out when
 * flip is false. */
static void wall(mesher *M, size_t P, size_t Q, double z0, double z1, bool flip)
{
    uint32_t i = vid(M, P, z0), ie = vid(M, P, z1), j = vid(M, Q, z0), je = vid(M, Q, z1);
    while (i < ie || j < je) {
        bool adv_q = i >= ie || (j < je && M->z[j + 1] <= M->z[i + 1]);
        uint32_t a = i, b = j, c = adv_q ? j + 1 : i + 1;
        if (flip)
            tri(M, a, c, b);
        else
            tri(M, a, b, c);
        if (adv_q)
            j++;
        else
            i++;
    }
}

/* Pieces of a minus b (closed intervals; a or b may be NULL = empty). */
static void walls_between(mesher *M, const gc_ray *a, const gc_ray *b, size_t P, size_t Q, bool flip)
{
    if (!a)
        return;
    int j = 0;
    for (int i = 0; i < a->n; i++) {
        double x = a->iv[2 * i], y = a->iv[2 * i + 1];
        while (b && j < b->n && b->iv[2 * j + 1] <= x)
            j++;
        for (int q = j; b && q < b->n && b->iv[2 * q] < y; q++) {
            if (b->iv[2 * q] > x)
                wall(M, P, Q, x, b->iv[2 * q], flip);
            x = fmax(x, b->iv[2 * q + 1]);
        }
        if (y > x)
            wall(M, P, Q, x, y, flip);
    }
}

static void columns(mesher *M)
{
    const mg_sim *s = M->s;
    for (int j = 0; j < s->n[1]; j++)
        for (int i = 0; i < s->n[0]; i++) {
            const gc_ray *r = column(s, i, j);
            size_t L00 = corner(s, i, j), L10 = corner(s, i + 1, j), L11 = corner(s, i + 1, j + 1),
                   L01 = corner(s, i, j + 1);
            for (int e = 0; e < r->n; e++) {
                double za = r->iv[2 * e], zb = r->iv[2 * e + 1];
                tri(M, vid(M, L00, zb), vid(M, L10, zb), vid(M, L11, zb));
                tri(M, vid(M, L00, zb), vid(M, L11, zb), vid(M, L01, zb));
                tri(M, vid(M, L00, za), vid(M, L11, za), vid(M, L10, za));
                tri(M, vid(M, L00, za), vid(M, L01, za), vid(M, L11, za));
            }
        }
    /* Walls across x (between columns i-1 and i) and across y (j-1 and j). */
    for (int j = 0; j < s->n[1]; j++)
        for (int i = 0; i <= s->n[0]; i++) {
            const gc_ray *l = column(s, i - 1, j), *r = column(s, i, j);
            size_t P = corner(s, i, j), Q = corner(s, i, j + 1);
            walls_between(M, l, r, P, Q, false);
            walls_between(M, r, l, P, Q, true);
        }
    for (int j = 0; j <= s->n[1]; j++)
        for (int i = 0; i < s->n[0]; i++) {
            const gc_ray *d = column(s, i, j - 1), *u = column(s, i, j);
            size_t P = corner(s, i, j), Q = corner(s, i + 1, j);
            walls_between(M, d, u, P, Q, true);
            walls_between(M, u, d, P, Q, false);
        }
}

mg_status mg_sim_mesh(const mg_sim *s, mg_mesh *out, mg_error *err)
{
    mesher M = {s, out, NULL, NULL, false};
    if (!build_corners(&M)) {
        free(M.off);
        free(M.z);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory meshing the dexels");
    }
    size_t nc = (size_t)(s->n[0] + 1) * (size_t)(s->n[1] + 1), nv = M.off[nc];
    if (nv > UINT32_MAX / 2) {
        free(M.off);
        free(M.z);
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "mesh too large: choose a coarser resolution");
    }
    out->v = malloc((nv ? nv : 1) * 3 * sizeof *out->v);
    if (!out->v) {
        free(M.off);
        free(M.z);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory meshing the dexels");
    }
    out->nv = out->capv = nv;
    for (int cj = 0; cj <= s->n[1]; cj++)
        for (int ci = 0; ci <= s->n[0]; ci++) {
            size_t L = corner(s, ci, cj);
            for (size_t k = M.off[L]; k < M.off[L + 1]; k++) {
                out->v[3 * k] = s->lo.x + ci * s->h[0];
                out->v[3 * k + 1] = s->lo.y + cj * s->h[1];
                out->v[3 * k + 2] = isnan(M.z[k]) ? s->lo.z : M.z[k];
            }
        }
    columns(&M);
    free(M.off);
    free(M.z);
    if (M.failed)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory meshing the dexels");
    return MG_OK;
}

/* ---- deviation picture ---- */

static void view(const mg_sim *sim, const mg_sim *model, double tol, int k, mg_image *im, int x0, int scale)
{
    int A = gc_axis_a(k), B = gc_axis_b(k);
    /* Horizontal: the first of (A, B) that is not Z, vertical: the other, Z up. */
    bool swap = A == 2;
    int nh = swap ? sim->n[B] : sim->n[A], nv = swap ? sim->n[A] : sim->n[B];
    double lo = mg_v3_get(sim->lo, k), ext = mg_v3_get(sim->hi, k) - lo;
    for (int v = 0; v < nv; v++)
        for (int u = 0; u < nh; u++) {
            int i = swap ? v : u, j = swap ? u : v;
            const gc_ray *r = &sim->rays[k][gc_ray_index(sim, k, i, j)];
            const gc_ray *m = &model->rays[k][gc_ray_index(model, k, i, j)];
            unsigned char c[3] = {255, 255, 255};
            if (r->n) { /* shade by the nearest material seen from +k */
                double f = (r->iv[2 * r->n - 1] - lo) / ext;
                unsigned char g = (unsigned char)(70 + 160 * fmax(0.0, fmin(1.0, f)));
                c[0] = c[1] = c[2] = g;
            }
            bool gouge = gc_ray_minus_length(m, r) > tol, left = gc_ray_minus_length(r, m) > tol;
            if (gouge)
                c[0] = 230, c[1] = 30, c[2] = left ? 200 : 30;
            else if (left)
                c[0] = 40, c[1] = 90, c[2] = 230;
            for (int dy = 0; dy < scale; dy++)
                for (int dx = 0; dx < scale; dx++) {
                    int px = x0 + u * scale + dx, py = (nv - 1 - v) * scale + dy;
                    memcpy(im->rgb + 3 * ((size_t)py * (size_t)im->w + (size_t)px), c, 3);
                }
        }
}

mg_status mg_sim_diff_png(const mg_sim *sim, const mg_sim *model, double tol, const char *path, mg_error *err)
{
    int dims[3][2], maxd = 1;
    for (int k = 0; k < 3; k++) {
        int A = gc_axis_a(k), B = gc_axis_b(k);
        bool swap = A == 2;
        dims[k][0] = swap ? sim->n[B] : sim->n[A];
        dims[k][1] = swap ? sim->n[A] : sim->n[B];
        maxd = dims[k][0] > maxd ? dims[k][0] : maxd;
        maxd = dims[k][1] > maxd ? dims[k][1] : maxd;
    }
    int scale = maxd >= 400 ? 1 : 400 / maxd, gap = 8, w = 0, h = 0;
    for (int k = 0; k < 3; k++) {
        w += dims[k][0] * scale + (k ? gap : 0);
        h = dims[k][1] * scale > h ? dims[k][1] * scale : h;
    }
    if ((double)w * h > 1.0e8)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "--diff picture too large: choose a coarser resolution");
    mg_image im = {w, h, malloc((size_t)w * (size_t)h * 3)};
    if (!im.rgb)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    memset(im.rgb, 255, (size_t)w * (size_t)h * 3);
    int x0 = 0;
    static const int order[3] = {2, 0, 1}; /* along Z (top), X, Y */
    for (int q = 0; q < 3; q++) {
        view(sim, model, tol, order[q], &im, x0, scale);
        x0 += dims[order[q]][0] * scale + gap;
    }
    mg_status st = mg_image_write_png(&im, path, err);
    free(im.rgb);
    return st;
}
