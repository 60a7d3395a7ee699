/* Private to src/analysis/coupling*.c: the two passes of the coupling metrics. */
#ifndef MG_AN_COUPLING_H
#define MG_AN_COUPLING_H

#include "an_internal.h"

#include <stdint.h>

typedef struct box3 { mg_vec3 lo, hi; } box3;
static inline void box_add(box3 *b, int axis, double v)
{
    mg_v3_set(&b->lo, axis, fmin(mg_v3_get(b->lo, axis), v));
    mg_v3_set(&b->hi, axis, fmax(mg_v3_get(b->hi, axis), v));
}
static inline void box_merge(box3 *b, const box3 *o)
{
    b->lo = mg_v3_min(b->lo, o->lo);
    b->hi = mg_v3_max(b->hi, o->hi);
}
static inline box3 box_empty(void)
{
    return (box3){{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
}
static inline bool box_is_empty(const box3 *b) { return b->lo.x > b->hi.x; }
static inline mg_vec3 axis_vec(int k)
{
    mg_vec3 e = {0, 0, 0};
    mg_v3_set(&e, k, 1);
    return e;
}
/* index of pair (a, b), a < b, of np parts */
static inline size_t pair_index(size_t a, size_t b, size_t np) { return a * np - a * (a + 1) / 2 + (b - a - 1); }

/* ---- voxel pass (coupling_voxel.c) */
typedef struct vox_ctx {
    const mg_eval *a, *d;
    size_t np, npairs;
    int L, I, J;        /* line axis and the two transverse axes */
    long n[3];
    double h;
    mg_vec3 lo;
    mg_ivals *design;   /* nlines * np: design intervals on the cell-centre lines */
    int k;              /* samples per cell and axis (k^2 sub-lines, k points along each) */
    bool per_line;      /* every prism queried per line (the reference path, for tests) */
} vox_ctx;
/* ---- prism line tables on the grid (coupling_grid.c) */
/* The lines of the voxel pass with k^2 sub-lines per cell (k = 1: the cell-centre lines)
 * have fixed world coordinates per axis: line value f along I (or J) is cell f / k^2 at
 * offset f % k^2. An an_grid holds, for every prism of an evaluator whose map from the
 * world is an exact signed permutation and whose normal is across the lines, its
 * intervals per line value, bit for bit those of a per-line query; other prisms are
 * queried per line. */
typedef struct an_grid an_grid;
typedef struct an_line_memo an_line_memo;
typedef struct an_grid_scratch {
    mg_ivals *q;            /* per prism: the line's intervals of a queried prism */
    size_t nq;
    const mg_ivals **list;  /* per prism: the line's intervals (table, memo or q) */
    mg_ivals c;
    an_line_memo *lm;       /* lists of planar prisms by their 2D line (NULL: none) */
} an_grid_scratch;
mg_status an_grid_build(const vox_ctx *v, const mg_eval *e, int k, an_grid **out, mg_error *err);
void an_grid_free(an_grid *g);
size_t an_grid_nprism(const an_grid *g);
mg_status an_grid_scratch_init(const an_grid *g, an_grid_scratch *s, mg_error *err);
void an_grid_scratch_free(an_grid_scratch *s);
/* Every prism's intervals on line (fI, fJ) into s->list; key[i] (one per prism) is an id
 * of that list (equal ids: equal lists); *keyed is false when some list has no id. */
mg_status an_grid_line(const an_grid *g, long fI, long fJ, an_grid_scratch *s, uint32_t *key, bool *keyed,
                       mg_error *err);
/* Every prism a side prism or axial (along the lines with an exact map)? */
bool an_grid_rows(const an_grid *g);
/* The row signature of line value fI along I, one entry per prism (a side prism: its
 * list id when its lists follow I, its depth test when they follow J; an axial prism: 0,
 * only where the row misses its profile's box), such that the lists of line (fI, fJ) are
 * a function of the signature and fJ; false where there is none. */
bool an_grid_row_sig(const an_grid *g, long fI, uint32_t *sig);
/* Part x's intervals on the line an_grid_line last filled (stock minus cuts, clipped to
 * the voxel pass's t range). */
mg_status an_grid_part(const an_grid *g, size_t x, an_grid_scratch *s, mg_ivals *out, mg_error *err);

/* End points of the intervals on a line, for a sweep over all of them: part `part`
 * (numbered from the caller's base), its stock (clipped as an_grid_part clips it) or a
 * cut, +1 where an interval starts and -1 where it ends. */
typedef struct an_event {
    double t;
    uint32_t part;
    int16_t delta;
    int16_t stock;
} an_event;
typedef struct an_events {
    an_event *e, *tmp;
    size_t n, cap;
    size_t *run, nrun, caprun; /* starts of the sorted runs */
} an_events;
/* Append the events of every part of the line an_grid_line last filled (parts numbered
 * from base); cuts of a part whose clipped stock is empty are left out. */
mg_status an_grid_events(const an_grid *g, const an_grid_scratch *s, uint32_t base, an_events *ev, mg_error *err);
mg_status an_events_add(an_events *ev, const mg_ivals *iv, uint32_t part, int stock, double lo, double hi,
                        mg_error *err);
/* Sort the events by t (merging the runs). */
mg_status an_events_sort(an_events *ev, mg_error *err);
void an_events_free(an_events *ev);

/* design intervals on every cell-centre line, and the interface boxes of the pairs */
mg_status an_voxel_design(vox_ctx *v, box3 *iface, mg_error *err);
mg_status an_voxel_metrics(vox_ctx *v, const box3 *omega_pairs, mg_coupling *out, int64_t *pair_ov,
                           int64_t *pair_gap, int64_t *tot, mg_error *err);

/* ---- exact slice-wise pass (coupling_exact.c) */
/* slices perpendicular to axis A over [wlo, whi]; d NULL: only the pair overlaps of a
 * (out->pairs[k].overlap; the assembly check's states) */
mg_status an_exact_metrics(const mg_eval *a, const mg_eval *d, const mg_coupling_opts *o, int A,
                           const box3 *omega_pairs, size_t npairs, double wlo, double whi, mg_coupling *out,
                           mg_error *err);
/* the slice axis: from the cut normals, else the longest extent */
int an_choose_axis(const mg_eval *a);

#endif
