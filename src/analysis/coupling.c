/* Coupling metrics: overlap, gap (within Omega), violation and design deviation, both
 * slice-wise exact (2D booleans on sections, Gauss-Legendre between breakpoints) and on
 * a voxel grid (point membership at k^3 stratified points per cell, k = 1: the cell
 * centre; computed exactly per grid line). */
#include "coupling.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void mg_coupling_free(mg_coupling *c)
{
    if (!c)
        return;
    free(c->pairs);
    c->pairs = NULL;
    c->npairs = 0;
}

mg_coupling_opts mg_coupling_opts_default(void)
{
    return (mg_coupling_opts){.tau = MG_TAU_DEFAULT,
                              .voxels = MG_VOXELS_DEFAULT,
                              .margin = NAN,
                              .gauss = 5,
                              .flatten_tol = MG_EVAL_FLATTEN_TOL,
                              .voxel_samples = MG_VOXEL_SAMPLES_DEFAULT};
}

/* ------------------------------------------------------------------ driver */

mg_status mg_coupling_compute(const mg_eval *a, const mg_eval *design,
                              const mg_coupling_opts *opt, mg_coupling *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_coupling_opts o = opt ? *opt : mg_coupling_opts_default();
    if (!(o.tau > 0))
        o.tau = MG_TAU_DEFAULT;
    if (o.voxels <= 0)
        o.voxels = MG_VOXELS_DEFAULT;
    if (o.voxel_samples <= 0)
        o.voxel_samples = MG_VOXEL_SAMPLES_DEFAULT;
    if (o.voxel_samples > 8)
        o.voxel_samples = 8;
    if (a->nparts != design->nparts)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the model and the design differ in parts (%zu vs %zu)",
                       a->nparts, design->nparts);
    const size_t np = a->nparts;
    out->tau = o.tau;
    size_t npairs = np * (np - (np > 0)) / 2;
    out->pairs = calloc(npairs ? npairs : 1, sizeof *out->pairs);
    box3 *iface = calloc(npairs ? npairs : 1, sizeof *iface);
    box3 *omega = calloc(npairs ? npairs : 1, sizeof *omega);
    int64_t *pov = calloc(npairs + 1, sizeof *pov), *pgap = calloc(npairs + 1, sizeof *pgap);
    if (!out->pairs || !iface || !omega || !pov || !pgap) {
        free(iface);
        free(omega);
        free(pov);
        free(pgap);
        mg_coupling_free(out);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    out->npairs = npairs;
    for (size_t x = 0, k = 0; x < np; x++)
        for (size_t y = x + 1; y < np; y++, k++) {
            out->pairs[k].a = x;
            out->pairs[k].b = y;
            iface[k] = box_empty();
        }
    /* grid over the union of the stock boxes (model and design) */
    box3 all = box_empty();
    for (size_t i = 0; i < np; i++) {
        box3 b;
        mg_eval_part_bbox(&a->parts[i], &b.lo, &b.hi);
        box_merge(&all, &b);
        mg_eval_part_bbox(&design->parts[i], &b.lo, &b.hi);
        box_merge(&all, &b);
    }
    mg_status st = MG_OK;
    size_t nlines = 0;
    vox_ctx v = {0};
    v.a = a;
    v.d = design;
    v.np = np;
    v.npairs = npairs;
    v.k = o.voxel_samples;
    v.per_line = o.voxel_per_line;
    out->voxel_samples = v.k;
    if (np == 0 || box_is_empty(&all)) {
        st = MG_OK;
        goto done;
    }
    double emin = INFINITY, emax = 0;
    for (int k = 0; k < 3; k++) {
        double e = mg_v3_get(all.hi, k) - mg_v3_get(all.lo, k);
        if (e > 0)
            emin = fmin(emin, e);
        if (e > emax) {
            emax = e;
            v.L = k;
        }
    }
    if (!isfinite(emin)) {
        st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "the joint has no volume");
        goto done;
    }
    /* cell: the thinnest stock extent over the parts / N (30 / 256 for the paper's 30 mm
     * stock), coarsened if needed so that the grid has at most 4 N^2 lines */
    double smin = INFINITY;
    for (size_t i = 0; i < np; i++) {
        const mg_eval_part *p = &a->parts[i];
        for (int k = 0; k < 3; k++) {
            double e = mg_v3_get(p->hi, k) - mg_v3_get(p->lo, k);
            if (e > 0)
                smin = fmin(smin, e);
        }
    }
    if (!isfinite(smin))
        smin = emin;
    v.h = smin / o.voxels;
    {
        double e1 = 0, e2 = 0; /* the two extents across the lines */
        for (int k = 0; k < 3; k++) {
            if (k == v.L)
                continue;
            double e = mg_v3_get(all.hi, k) - mg_v3_get(all.lo, k);
            if (e1 == 0)
                e1 = e;
            else
                e2 = e;
        }
        double maxlines = 4.0 * o.voxels * o.voxels;
        if ((e1 / v.h) * (e2 / v.h) > maxlines)
            v.h = sqrt(e1 * e2 / maxlines);
    }
    v.lo = all.lo;
    for (int k = 0; k < 3; k++) {
        double e = mg_v3_get(all.hi, k) - mg_v3_get(all.lo, k);
        v.n[k] = (long)ceil(e / v.h - 1e-9);
        if (v.n[k] < 1)
            v.n[k] = 1;
        out->grid[k] = (int)v.n[k];
    }
    v.I = (v.L + 1) % 3;
    v.J = (v.L + 2) % 3;
    out->voxel_cell = v.h;
    nlines = (size_t)(v.n[v.I] * v.n[v.J]);
    v.design = v.per_line ? calloc(nlines * np, sizeof *v.design) : NULL; /* the tables need none */
    if (v.per_line && !v.design) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel grid)");
        goto done;
    }
    st = an_voxel_design(&v, iface, err);
    if (st)
        goto done;
    double margin = isnan(o.margin) ? 2 * a->radius + v.h : o.margin;
    if (!(margin >= 0))
        margin = v.h;
    box3 om_all = box_empty();
    for (size_t k = 0; k < npairs; k++) {
        omega[k] = iface[k];
        if (!box_is_empty(&iface[k])) {
            out->pairs[k].mating = true;
            omega[k].lo = mg_v3_sub(omega[k].lo, (mg_vec3){margin, margin, margin});
            omega[k].hi = mg_v3_add(omega[k].hi, (mg_vec3){margin, margin, margin});
            box_merge(&om_all, &omega[k]);
        }
        out->pairs[k].omega_lo = omega[k].lo;
        out->pairs[k].omega_hi = omega[k].hi;
    }
    out->omega_lo = om_all.lo;
    out->omega_hi = om_all.hi;
    int64_t tot[3] = {0, 0, 0};
    st = an_voxel_metrics(&v, omega, out, pov, pgap, tot, err);
    if (st)
        goto done;
    double cell = v.h * v.h * v.h / ((double)v.k * v.k * v.k); /* volume of one sample */
    int64_t ovsum = 0;
    for (size_t k = 0; k < npairs; k++) {
        out->pairs[k].voxel_overlap = (double)pov[k] * cell;
        out->pairs[k].voxel_gap = (double)pgap[k] * cell;
        ovsum += pov[k];
    }
    out->voxel_overlap = (double)(np > 2 ? tot[0] : ovsum) * cell;
    out->voxel_gap = (double)tot[1] * cell;
    out->voxel_deviation = (double)tot[2] * cell;
    out->voxel_violation = out->voxel_overlap + out->voxel_gap;
    if (!o.skip_exact) {
        int A = o.axis >= 1 && o.axis <= 3 ? o.axis - 1 : an_choose_axis(a);
        out->axis = A;
        st = an_exact_metrics(a, design, &o, A, omega, npairs, mg_v3_get(all.lo, A), mg_v3_get(all.hi, A), out, err);
        if (st)
            goto done;
        out->violation = out->overlap + out->gap;
        out->coupled = out->violation < o.tau;
    } else {
        out->axis = -1;
        out->overlap = out->voxel_overlap;
        out->gap = out->voxel_gap;
        out->deviation = out->voxel_deviation;
        out->violation = out->voxel_violation;
        for (size_t k = 0; k < npairs; k++) {
            out->pairs[k].overlap = out->pairs[k].voxel_overlap;
            out->pairs[k].gap = out->pairs[k].voxel_gap;
        }
        out->coupled = out->voxel_violation < o.tau;
    }
done:
    if (v.design) {
        for (size_t k = 0; k < nlines * np; k++)
            mg_ivals_free(&v.design[k]);
        free(v.design);
    }
    free(iface);
    free(omega);
    free(pov);
    free(pgap);
    if (st)
        mg_coupling_free(out);
    return st;
}
