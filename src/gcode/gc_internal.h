/* Private helpers of the gcode module (reader, simulation, outputs). */
#ifndef MG_GC_INTERNAL_H
#define MG_GC_INTERNAL_H

#include "migumi/gcode.h"
#include "migumi/vec.h"

/* A dexel ray's material: sorted disjoint closed intervals [iv[2i], iv[2i+1]]. */
typedef struct gc_ray {
    double *iv;
    int n, cap;
    double in[4]; /* storage for up to two intervals without allocation */
} gc_ray;

struct mg_sim {
    mg_sim_opts o;
    mg_vec3 lo, hi;
    int n[3];         /* cells per axis */
    double h[3];      /* spacing per axis */
    gc_ray *rays[3];  /* rays along axis k: index (a, b) over the other two axes (k+1, k+2) */
    size_t nrays[3];
    double stock_volume;
};

/* Axes across ray direction k: a = (k + 1) % 3, b = (k + 2) % 3; ray (i, j) of axis k
 * lies at a-coordinate cell i and b-coordinate cell j. */
static inline int gc_axis_a(int k) { return (k + 1) % 3; }
static inline int gc_axis_b(int k) { return (k + 2) % 3; }
static inline size_t gc_ray_index(const struct mg_sim *s, int k, int i, int j)
{
    return (size_t)j * (size_t)s->n[gc_axis_a(k)] + (size_t)i;
}
static inline double gc_cell_center(const struct mg_sim *s, int axis, int i)
{
    return mg_v3_get(s->lo, axis) + ((double)i + 0.5) * s->h[axis];
}

/* Subtract [a, b] from a ray; returns the length removed (or -1 on allocation failure). */
double gc_ray_subtract(gc_ray *r, double a, double b);
/* Material length of a ray inside [a, b]. */
double gc_ray_overlap(const gc_ray *r, double a, double b);

/* Intervals of the line P + t D (machine frame, D unit) inside the swept volume of the
 * tool (flat end at the tool point, unbounded toward +z) along a move; t in [t0, t1].
 * Pushes at most a few intervals into out (unsorted; possibly overlapping). */
typedef struct gc_span { double a, b; } gc_span;
typedef struct gc_sweep {
    const mg_gc_move *m;
    double r;
    mg_vec3 *chord;   /* flattened arc points (NULL when solved in closed form) */
    size_t nchord;
    double *box;      /* per block of GC_CHORD_BLOCK chords: x0 x1 y0 y1 (grown by r), z0 */
} gc_sweep;
#define GC_CHORD_BLOCK 16
int gc_sweep_line(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, gc_span *out, int cap);
/* Flatten an arc for rays that are neither along nor across its axis; false on no memory. */
bool gc_sweep_prepare(gc_sweep *sw, const mg_gc_move *m, double r);
void gc_sweep_release(gc_sweep *sw);
/* One straight move's interval (the swept volume is convex): fast paths for lines along
 * and across the tool, else the general (t, s) region solver (exposed for tests). */
bool gc_sweep_segment_general(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                              double *ta, double *tb);
bool gc_sweep_segment(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                      double *ta, double *tb);



/* Length of (a minus b), pieces shorter than 1e-4 mm ignored. */
double gc_ray_minus_length(const gc_ray *a, const gc_ray *b);
#endif
