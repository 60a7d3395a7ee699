/* Measuring dexels: volume with sub-cell wall positions, and comparison with a model.
 *
 * Volume. Each voxel (cell i, j, l of the three grids) has three rays through its centre,
 * one per axis; each ray's material fraction inside the voxel is exact along that ray. A
 * wall crossing the voxel is seen exactly by the ray most nearly along its normal, the
 * one whose fraction is nearest 1/2 (the others read 0 or 1, or cross it far from the
 * centre). So every voxel that some ray's interval ends in takes that fraction; all
 * others are wholly in or out. The sum is the Z dexels' volume plus these corrections:
 * exact for planes across an axis, first-order for other planes and curved walls. */
#include "gc_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const gc_ray *ray_at(const mg_sim *s, int k, int i, int j)
{
    return &s->rays[k][gc_ray_index(s, k, i, j)];
}

static double frac(const mg_sim *s, int k, const gc_ray *r, int cell)
{
    double c = gc_cell_center(s, k, cell), h = s->h[k];
    return gc_ray_overlap(r, c - 0.5 * h, c + 0.5 * h) / h;
}

static double choose(double fx, double fy, double fz)
{
    double f[3] = {fx, fy, fz}, best = NAN, bd = 2;
    for (int k = 0; k < 3; k++)
        if (f[k] > 1e-12 && f[k] < 1 - 1e-12 && fabs(f[k] - 0.5) < bd) {
            bd = fabs(f[k] - 0.5);
            best = f[k];
        }
    if (isnan(best))
        best = fx + fy + fz >= 1.5 ? 1.0 : 0.0;
    return best;
}

static void mark(uint64_t *bits, const mg_sim *s, int ix, int iy, int iz)
{
    size_t v = ((size_t)iz * (size_t)s->n[1] + (size_t)iy) * (size_t)s->n[0] + (size_t)ix;
    bits[v >> 6] |= (uint64_t)1 << (v & 63);
}

static int cell_of(const mg_sim *s, int k, double t)
{
    double f = floor((t - mg_v3_get(s->lo, k)) / s->h[k]);
    return (int)fmax(0.0, fmin((double)(s->n[k] - 1), f));
}

/* Mark every voxel an interval end of some ray falls in. */
static void mark_ends(uint64_t *bits, const mg_sim *s)
{
    for (int k = 0; k < 3; k++) {
        int A = gc_axis_a(k), B = gc_axis_b(k);
        for (int j = 0; j < s->n[B]; j++)
            for (int i = 0; i < s->n[A]; i++) {
                const gc_ray *r = ray_at(s, k, i, j);
                for (int e = 0; e < 2 * r->n; e++) {
                    int c[3];
                    c[A] = i;
                    c[B] = j;
                    c[k] = cell_of(s, k, r->iv[e]);
                    mark(bits, s, c[0], c[1], c[2]);
                }
            }
    }
}

static double voxel_correction(const mg_sim *s, int ix, int iy, int iz)
{
    /* X rays are indexed (y, z), Y rays (z, x), Z rays (x, y). */
    double fx = frac(s, 0, ray_at(s, 0, iy, iz), ix);
    double fy = frac(s, 1, ray_at(s, 1, iz, ix), iy);
    double fz = frac(s, 2, ray_at(s, 2, ix, iy), iz);
    return choose(fx, fy, fz) - fz;
}

double mg_sim_volume(const mg_sim *s)
{
    double cell = s->h[0] * s->h[1], vz = 0;
    for (size_t i = 0; i < s->nrays[2]; i++) {
        const gc_ray *r = &s->rays[2][i];
        for (int e = 0; e < r->n; e++)
            vz += r->iv[2 * e + 1] - r->iv[2 * e];
    }
    vz *= cell;
    size_t nvox = (size_t)s->n[0] * (size_t)s->n[1] * (size_t)s->n[2];
    uint64_t *bits = calloc((nvox + 63) / 64, sizeof *bits);
    double *layer = calloc((size_t)s->n[2], sizeof *layer);
    if (!bits || !layer) { /* no memory for the refinement: the plain Z-dexel volume */
        free(bits);
        free(layer);
        return vz;
    }
    mark_ends(bits, s);
    int nz = s->n[2];
    size_t layer_vox = (size_t)s->n[0] * (size_t)s->n[1];
#pragma omp parallel for schedule(dynamic, 4)
    for (int iz = 0; iz < nz; iz++) {
        double sum = 0;
        size_t v0 = (size_t)iz * layer_vox, v1 = v0 + layer_vox;
        for (size_t w = v0 >> 6; w <= (v1 - 1) >> 6; w++) {
            uint64_t word = bits[w];
            while (word) {
                int b = __builtin_ctzll(word);
                word &= word - 1;
                size_t v = (w << 6) + (size_t)b;
                if (v < v0 || v >= v1)
                    continue;
                size_t in = v - v0;
                sum += voxel_correction(s, (int)(in % (size_t)s->n[0]), (int)(in / (size_t)s->n[0]), iz);
            }
        }
        layer[iz] = sum;
    }
    double corr = 0;
    for (int iz = 0; iz < nz; iz++)
        corr += layer[iz];
    free(bits);
    free(layer);
    return vz + corr * cell * s->h[2];
}

/* ---- comparison ---- */

typedef struct row_result {
    double gouge, leftover;            /* length sums */
    double max_g, max_l;
    mg_vec3 at_g, at_l;
} row_result;

/* a - b for sorted interval lists; calls back with each piece. */
typedef struct diff_ctx {
    const mg_sim *s;
    int k, A, B, i, j;
    mg_sim_dist_fn dist;
    void *ctx;
} diff_ctx;

static mg_vec3 ray_point(const diff_ctx *d, double t)
{
    mg_vec3 p = {0, 0, 0};
    mg_v3_set(&p, d->A, gc_cell_center(d->s, d->A, d->i));
    mg_v3_set(&p, d->B, gc_cell_center(d->s, d->B, d->j));
    mg_v3_set(&p, d->k, t);
    return p;
}

static void piece(const diff_ctx *d, double a, double b, double *sum, double *mx, mg_vec3 *at)
{
    if (b - a <= 1e-4)
        return;
    *sum += b - a;
    if (!d) /* lengths only */
        return;
    double ts[3] = {a, 0.5 * (a + b), b};
    for (int q = 0; q < 3; q++) {
        mg_vec3 p = ray_point(d, ts[q]);
        double depth = d->dist ? fabs(d->dist(d->ctx, p)) : b - a;
        if (depth > *mx) {
            *mx = depth;
            *at = p;
        }
    }
}

static void subtract_lists(const diff_ctx *d, const gc_ray *a, const gc_ray *b, double *sum, double *mx, mg_vec3 *at)
{
    int j = 0;
    for (int i = 0; i < a->n; i++) {
        double x = a->iv[2 * i], y = a->iv[2 * i + 1];
        while (j < b->n && b->iv[2 * j + 1] <= x)
            j++;
        int q = j;
        while (q < b->n && b->iv[2 * q] < y) {
            if (b->iv[2 * q] > x)
                piece(d, x, b->iv[2 * q], sum, mx, at);
            x = fmax(x, b->iv[2 * q + 1]);
            q++;
        }
        if (y > x)
            piece(d, x, y, sum, mx, at);
    }
}

mg_status mg_sim_compare_model(const mg_sim *sim, const mg_sim *model, mg_sim_dist_fn dist, void *ctx,
                               mg_sim_compare *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    for (int k = 0; k < 3; k++)
        if (sim->n[k] != model->n[k] || fabs(sim->h[k] - model->h[k]) > 1e-12)
            return mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0, "model and simulation grids differ");
    out->sim_volume = mg_sim_volume(sim);
    out->model_volume = mg_sim_volume(model);
    for (int k = 0; k < 3; k++) {
        int A = gc_axis_a(k), B = gc_axis_b(k), nb = sim->n[B];
        row_result *rows = calloc((size_t)nb, sizeof *rows);
        if (!rows)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
#pragma omp parallel for schedule(dynamic, 4)
        for (int j = 0; j < nb; j++) {
            row_result *rr = &rows[j];
            for (int i = 0; i < sim->n[A]; i++) {
                diff_ctx d = {sim, k, A, B, i, j, dist, ctx};
                const gc_ray *rs = ray_at(sim, k, i, j), *rm = ray_at(model, k, i, j);
                subtract_lists(&d, rm, rs, &rr->gouge, &rr->max_g, &rr->at_g);
                subtract_lists(&d, rs, rm, &rr->leftover, &rr->max_l, &rr->at_l);
            }
        }
        double cell = sim->h[A] * sim->h[B];
        for (int j = 0; j < nb; j++) {
            out->gouge_volume += rows[j].gouge * cell / 3.0;
            out->leftover_volume += rows[j].leftover * cell / 3.0;
            if (rows[j].max_g > out->max_gouge) {
                out->max_gouge = rows[j].max_g;
                out->gouge_at = rows[j].at_g;
            }
            if (rows[j].max_l > out->max_leftover) {
                out->max_leftover = rows[j].max_l;
                out->leftover_at = rows[j].at_l;
            }
        }
        free(rows);
    }
    return MG_OK;
}

double gc_ray_minus_length(const gc_ray *a, const gc_ray *b)
{
    double sum = 0, mx = 0;
    mg_vec3 at;
    subtract_lists(NULL, a, b, &sum, &mx, &at);
    return sum;
}
