/* Tri-dexel material removal: rays along the part frame's X, Y and Z through every cell
 * centre, each holding the exact intervals of material left (see gcode.h and
 * docs/simulate.md). Moves are binned into tiles of rays; tiles run in parallel, each
 * applying its moves in program order, so every ray sees the program's order and the
 * result does not depend on the thread count. */
#include "gc_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>


mg_sim_opts mg_sim_opts_default(void)
{
    return (mg_sim_opts){.resolution = 0.1, .tool_radius = NAN, .flute = NAN, .plunge_feed = NAN,
                         .rapid_rate = 5000.0, .threads = 0};
}

/* ---- rays ---- */

static bool ray_reserve(gc_ray *r, int n)
{
    if (n <= 2 && r->iv == NULL) {
        r->iv = r->in;
        r->cap = 2;
        return true;
    }
    if (n <= r->cap)
        return true;
    int cap = r->cap < 4 ? 4 : 2 * r->cap;
    while (cap < n)
        cap *= 2;
    double *nv = malloc((size_t)cap * 2 * sizeof *nv);
    if (!nv)
        return false;
    if (r->n)
        memcpy(nv, r->iv, (size_t)r->n * 2 * sizeof *nv);
    if (r->iv != r->in)
        free(r->iv);
    r->iv = nv;
    r->cap = cap;
    return true;
}

static void ray_free(gc_ray *r)
{
    if (r->iv != r->in)
        free(r->iv);
    r->iv = NULL;
    r->n = r->cap = 0;
}

double gc_ray_subtract(gc_ray *r, double a, double b)
{
    double removed = 0;
    for (int i = 0; i < r->n; i++) {
        double x = r->iv[2 * i], y = r->iv[2 * i + 1];
        if (y <= a || x >= b)
            continue;
        if (x < a && y > b) { /* split */
            if (!ray_reserve(r, r->n + 1))
                return -1;
            memmove(r->iv + 2 * i + 2, r->iv + 2 * i, (size_t)(r->n - i) * 2 * sizeof *r->iv);
            r->n++;
            r->iv[2 * i + 1] = a;
            r->iv[2 * i + 2] = b;
            return b - a;
        }
        if (x < a) {
            removed += y - a;
            r->iv[2 * i + 1] = a;
        } else if (y > b) {
            removed += b - x;
            r->iv[2 * i] = b;
        } else {
            removed += y - x;
            memmove(r->iv + 2 * i, r->iv + 2 * i + 2, (size_t)(r->n - i - 1) * 2 * sizeof *r->iv);
            r->n--;
            i--;
        }
    }
    return removed;
}

double gc_ray_overlap(const gc_ray *r, double a, double b)
{
    double s = 0;
    for (int i = 0; i < r->n; i++) {
        double x = fmax(r->iv[2 * i], a), y = fmin(r->iv[2 * i + 1], b);
        if (y > x)
            s += y - x;
    }
    return s;
}

static bool ray_set(gc_ray *r, const mg_ivals *v)
{
    r->n = 0;
    if (!ray_reserve(r, (int)v->n))
        return false;
    int n = 0;
    for (size_t i = 0; i < v->n; i++)
        if (v->t[2 * i + 1] > v->t[2 * i]) {
            r->iv[2 * n] = v->t[2 * i];
            r->iv[2 * n + 1] = v->t[2 * i + 1];
            n++;
        }
    r->n = n;
    return true;
}

/* ---- creation ---- */

static mg_status init_rays(mg_sim *s, int k, mg_sim_stock_fn stock, void *ctx, mg_error *err)
{
    int na = s->n[gc_axis_a(k)], nb = s->n[gc_axis_b(k)];
    mg_status st = MG_OK;
    double t0 = mg_v3_get(s->lo, k), t1 = mg_v3_get(s->hi, k);
    mg_vec3 d = {k == 0, k == 1, k == 2};
#pragma omp parallel
    {
        mg_ivals iv = {0};
        mg_error e;
        mg_error_clear(&e);
#pragma omp for schedule(static)
        for (int j = 0; j < nb; j++) {
            for (int i = 0; i < na; i++) {
                mg_status lst;
#pragma omp atomic read
                lst = st;
                if (lst != MG_OK)
                    break;
                mg_ivals_clear(&iv);
                mg_vec3 p0 = {0, 0, 0};
                mg_v3_set(&p0, gc_axis_a(k), gc_cell_center(s, gc_axis_a(k), i));
                mg_v3_set(&p0, gc_axis_b(k), gc_cell_center(s, gc_axis_b(k), j));
                mg_status rs = stock(ctx, p0, d, t0, t1, &iv, &e);
                if (rs == MG_OK && !ray_set(&s->rays[k][gc_ray_index(s, k, i, j)], &iv))
                    rs = mg_fail(&e, MG_ERR_NOMEM, NULL, 0, 0, "out of memory for dexels");
                if (rs != MG_OK) {
#pragma omp critical(gc_init_err)
                    if (st == MG_OK) {
                        st = rs;
                        if (err)
                            *err = e;
                    }
                }
            }
        }
        mg_ivals_free(&iv);
    }
    return st;
}

mg_status mg_sim_new(mg_vec3 lo, mg_vec3 hi, const mg_sim_opts *o, mg_sim_stock_fn stock, void *ctx,
                     mg_sim **out, mg_error *err)
{
    return gc_sim_new(lo, hi, o, stock, ctx, true, out, err);
}

mg_status gc_sim_new(mg_vec3 lo, mg_vec3 hi, const mg_sim_opts *o, mg_sim_stock_fn stock, void *ctx,
                     bool stock_volume, mg_sim **out, mg_error *err)
{
    *out = NULL;
    if (!(o->resolution > 0) || !isfinite(o->resolution))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "resolution must be a positive number of mm");
    if (!(o->tool_radius > 0) || !isfinite(o->tool_radius) || o->tool_radius > 1000)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "tool radius must be in (0, 1000] mm");
    double n[3], total = 0;
    for (int k = 0; k < 3; k++) {
        double ext = mg_v3_get(hi, k) - mg_v3_get(lo, k);
        if (!(ext > 0) || !isfinite(ext))
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "empty or unbounded simulation box");
        n[k] = fmax(1.0, round(ext / o->resolution));
    }
    for (int k = 0; k < 3; k++)
        total += n[gc_axis_a(k)] * n[gc_axis_b(k)];
    if (total > MG_SIM_MAX_RAYS || n[0] * n[1] * n[2] > 4.0e9)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0,
                       "resolution %g mm needs %.3g dexels (at most %d): choose a coarser one", o->resolution,
                       total, MG_SIM_MAX_RAYS);
    mg_sim *s = calloc(1, sizeof *s);
    if (!s)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    s->o = *o;
    s->lo = lo;
    s->hi = hi;
    for (int k = 0; k < 3; k++) {
        s->n[k] = (int)n[k];
        s->h[k] = (mg_v3_get(hi, k) - mg_v3_get(lo, k)) / n[k];
    }
    mg_status st = MG_OK;
    for (int k = 0; k < 3 && st == MG_OK; k++) {
        s->nrays[k] = (size_t)s->n[gc_axis_a(k)] * (size_t)s->n[gc_axis_b(k)];
        s->rays[k] = calloc(s->nrays[k], sizeof *s->rays[k]);
        st = s->rays[k] ? init_rays(s, k, stock, ctx, err) : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    if (st != MG_OK) {
        mg_sim_free(s);
        return st;
    }
    s->stock_volume = stock_volume ? mg_sim_volume(s) : NAN;
    *out = s;
    return MG_OK;
}

void mg_sim_free(mg_sim *s)
{
    if (!s)
        return;
    for (int k = 0; k < 3; k++) {
        for (size_t i = 0; s->rays[k] && i < s->nrays[k]; i++)
            ray_free(&s->rays[k][i]);
        free(s->rays[k]);
    }
    free(s);
}

void mg_sim_grid(const mg_sim *s, int n[3], double h[3], mg_vec3 *lo)
{
    for (int k = 0; k < 3; k++) {
        n[k] = s->n[k];
        h[k] = s->h[k];
    }
    *lo = s->lo;
}

size_t mg_sim_ray(const mg_sim *s, int k, int i, int j, const double **iv)
{
    const gc_ray *r = &s->rays[k][gc_ray_index(s, k, i, j)];
    *iv = r->iv;
    return (size_t)r->n;
}

double mg_sim_stock_volume(const mg_sim *s) { return s->stock_volume; }
