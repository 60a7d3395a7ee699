/* Private helpers of the gcode module (reader, simulation, outputs). */
#ifndef MG_GC_INTERNAL_H
#define MG_GC_INTERNAL_H

#include "migumi/gcode.h"
#include "migumi/vec.h"

/* min and max without fmin/fmax's NaN rules, which keep gcc from inlining them in the
 * sweep's inner loops (every operand there is finite or an infinity). */
static inline double gc_min(double a, double b) { return a < b ? a : b; }
static inline double gc_max(double a, double b) { return a > b ? a : b; }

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

/* Whether a ray has material inside (a, b). */
static inline bool gc_ray_meets(const gc_ray *r, double a, double b)
{
    for (int i = 0; i < r->n; i++)
        if (r->iv[2 * i + 1] > a && r->iv[2 * i] < b)
            return true;
    return false;
}

/* mg_sim_new; without stock_volume the stock's volume is not measured (NAN), for dexels
 * that only hold a model. */
mg_status gc_sim_new(mg_vec3 lo, mg_vec3 hi, const mg_sim_opts *o, mg_sim_stock_fn stock, void *ctx,
                     bool stock_volume, mg_sim **out, mg_error *err);

/* Subtract [a, b] from a ray; returns the length removed (or -1 on allocation failure). */
double gc_ray_subtract(gc_ray *r, double a, double b);
/* Material length of a ray inside [a, b]. */
double gc_ray_overlap(const gc_ray *r, double a, double b);

/* Intervals of the line P + t D (machine frame, D unit) inside the swept volume of the
 * tool (flat end at the tool point, unbounded toward +z) along a move; t in [t0, t1].
 * Pushes at most a few intervals into out (unsorted; possibly overlapping). */
typedef struct gc_span { double a, b; } gc_span;
#define GC_ARC_WEDGES 2
typedef struct gc_arc_trig {
    double lo, hi;      /* angle range */
    int nw;             /* wedges (0: a full turn) */
    double end[2][2];   /* cos, sin of lo and hi */
    double wedge[GC_ARC_WEDGES + 1][2]; /* cos, sin of the wedge boundaries */
} gc_arc_trig;
typedef struct gc_sweep {
    const mg_gc_move *m;
    double r;
    double top;         /* highest tool point: lines across the tool above it see the whole move */
    gc_arc_trig trig;   /* arcs: the whole arc's angles */
    mg_vec3 *chord;   /* flattened arc points (NULL when solved in closed form) */
    size_t nchord;
    double *box;      /* per block of GC_CHORD_BLOCK chords: x0 x1 y0 y1 (grown by r), z0 */
} gc_sweep;
#define GC_CHORD_BLOCK 16
/* mat: the ray's material, or NULL; where given, spans that cannot meet it may be left out. */
int gc_sweep_line(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, const gc_ray *mat, gc_span *out,
                  int cap);
/* An arc's spans from its chords (gc_sweep_prepare made them). */
int gc_sweep_chords(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, const gc_ray *mat, gc_span *out,
                    int cap);
/* A move's sweep (no chords yet); then gc_sweep_prepare flattens an arc for rays that are
 * neither along nor across its axis (false on no memory). */
void gc_sweep_init(gc_sweep *sw, const mg_gc_move *m, double r);
bool gc_sweep_prepare(gc_sweep *sw);
void gc_sweep_release(gc_sweep *sw);
/* For lines oblique to the tool: the move's swept volume lies in the prism of a planar
 * region (the capsule of a straight move, the region within r of an XY arc) above its
 * lowest point, and is that prism for level moves, plunges and level XY arcs
 * (gc_sweep_is_prism). gc_sweep_shadow gives the spans of P + t D (t unbounded) whose xy
 * shadow lies in that region: at most cap (6 do); -1 where there is no such region
 * (G18/G19 arcs: gc_sweep_has_shadow is false). */
bool gc_sweep_has_shadow(const gc_sweep *sw);
bool gc_sweep_is_prism(const gc_sweep *sw);
int gc_sweep_shadow(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, gc_span *out, int cap);
/* One straight move's interval (the swept volume is convex): closed forms for lines
 * along and across the tool, and for oblique lines over level moves, plunges and ramps.
 * The general (t, s) region solver handles any case; the tests use it as a reference. */
bool gc_sweep_segment_general(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                              double *ta, double *tb);
/* A ramp (neither level nor a plunge) under a line oblique to the tool, in closed form. */
bool gc_sweep_ramp(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *ta,
                   double *tb);
bool gc_sweep_segment(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                      double *ta, double *tb);



/* Length of (a minus b), pieces shorter than 1e-4 mm ignored. */
double gc_ray_minus_length(const gc_ray *a, const gc_ray *b);
#endif
