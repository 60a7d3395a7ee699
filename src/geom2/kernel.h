/* Internal header of the geom2 kernel: segment geometry, tolerance, spatial index,
 * and the arrangement (split / classify / stitch) engine shared by normalisation,
 * booleans and offsets. Not part of the public API. See docs/geometry.md. */
#ifndef MG_GEOM2_KERNEL_H
#define MG_GEOM2_KERNEL_H

#include "migumi/geom2.h"

#include <stdint.h>

/* ---- tolerance policy ------------------------------------------------------------
 * One scale-aware tolerance: tol = MG_TOL_REL * S, S = the largest coordinate
 * magnitude / extent of the operation's input (and |d| for offsets), floored at
 * MG_TOL_MIN_SCALE. Points closer than tol are the same point; side probes sit at
 * MG_PROBE_FACTOR * tol from a curve (nearer where another piece is near: boolean.c);
 * features thinner than that are treated as having no interior. */
#define MG_TOL_REL 1e-9
#define MG_TOL_MIN_SCALE 1e-6
#define MG_PROBE_FACTOR 8.0
#define MG_COINCIDE_FACTOR 4.0
#define MG_REPAIR_FACTOR 1e4 /* stitching repairs gaps up to this many tol (1e-5 S) */
/* An arc whose sagitta (|bulge| * chord / 2) is at most MG_FLAT_FACTOR * tol is the same
 * curve as its chord within tolerance, and its centre (at about chord / (4 |bulge|))
 * would be too far away to compute end points or intersections from: it is read as a
 * line (on input and on output of every operation). */
#define MG_FLAT_FACTOR 1.0
/* An offset reads a corner whose turn is within this angle (radians) of +-pi as a
 * reversal with the sign of the offset distance (see offset.c). */
#define MG_REVERSAL_ANGLE 1e-3

/* The kernel's segment is the public mg_seg (geom2.h); tag = operand id in an
 * arrangement, loop = source loop. The arrangement only ever holds arcs with
 * |sweep| <= pi. */
typedef mg_seg gseg;

/* The piece of parent between parameters t0 < t1 with end points a, b (known to lie
 * on the parent within tolerance): inherits the centre and radius. */
void gseg_make_sub(gseg *s, const gseg *parent, mg_vec2 a, mg_vec2 b, double t0, double t1);
/* Signed curvature (+ turns left). */
double gseg_curvature(const gseg *s);
/* Number of crossings of the ray from p in +x (axis 0), +y (1), -x (2) or -y (3)
 * with the segment, with the half-open rule in the other coordinate (exact parity for points
 * not on the boundary). */
int gseg_ray_cross(const gseg *s, mg_vec2 p, int axis);
/* Parameter of a point known to be on (within tol of) the segment; -1 if off. */
double gseg_param(const gseg *s, mg_vec2 p, double tol);
/* Intersection points of two segments within tol (tangencies, touching end points
 * and the end points of coincident overlapping spans included). Returns count (<= 8). */
int gseg_intersect(const gseg *s, const gseg *t, double tol, mg_vec2 out[8]);
/* Is the angle on the arc (start a0, signed sweep)? */
bool g2_angle_on_arc(double ang, double a0, double sweep);

/* Build gsegs from a shape; arcs with |sweep| > pi are split; zero-length segments
 * skipped. *out malloc'd. Returns MG_ERR_NOMEM / MG_ERR_INPUT (non-finite). */
mg_status gsegs_from_loops(const mg_loop *loops, size_t nloops, int tag, gseg **out, size_t *n,
                           size_t *cap, mg_error *err);
double g2_scale_of_loops(const mg_loop *loops, size_t n);
/* Is the segment a -> b (bulge a.bulge) an arc flat enough to be read as a line? */
bool g2_bulge_is_flat(mg_vertex a, mg_vertex b, double tol);

/* ---- bounding volume hierarchy over segments ---- */
typedef struct bvh_node {
    mg_bbox2 bb;
    int32_t left, right; /* children, or -1 for a leaf */
    int32_t start, count;
} bvh_node;

typedef struct bvh {
    const gseg *segs;
    size_t nsegs;
    int32_t *idx;
    bvh_node *nodes;
    size_t nnodes;
} bvh;

mg_status bvh_build(bvh *t, const gseg *segs, size_t n, mg_error *err);
/* A tree over the segments in their own order (no sorting, O(n)): for sequences that
 * are already spatially coherent, such as loops, where only the pairs matter. */
mg_status bvh_build_seq(bvh *t, const gseg *segs, size_t n, mg_error *err);
void bvh_free(bvh *t);
/* Nearest segment distance (INFINITY if empty); closest point and segment index. */
double bvh_nearest(const bvh *t, mg_vec2 p, mg_vec2 *q, size_t *seg);
/* Is any segment closer than r to p? (early exit) */
bool bvh_any_within(const bvh *t, mg_vec2 p, double r);
/* Parity of crossings of a ray from p with the segments whose tag matches (tag < 0:
 * all). axis 0: along x, 1: along y, in the direction (+ or -) that leaves the
 * index's box soonest; axis -1: the shortest of all four directions. */
int bvh_parity(const bvh *t, mg_vec2 p, int axis, int tag);
/* bvh_any_within / bvh_parity ignoring the segments of one source loop (skip_loop < 0:
 * none). */
bool bvh_any_within_skip(const bvh *t, mg_vec2 p, double r, int skip_loop);
int bvh_parity_skip(const bvh *t, mg_vec2 p, int axis, int tag, int skip_loop);
/* bvh_any_within_skip that also gives, when true, a segment closer than r (*wit). */
bool bvh_within_witness(const bvh *t, mg_vec2 p, double r, int skip_loop, size_t *wit);
/* Is the segment closer than r to p by the very test bvh_any_within makes of each
 * segment? (When true, bvh_any_within over a set holding it is true: the walk reaches
 * every box within r.) */
bool gseg_within(const gseg *s, mg_vec2 p, double r);
/* The parity ray's direction from p (0: +x, 1: +y, 2: -x, 3: -y): along `axis` (0 or 1)
 * toward the nearer side of the box rb, or for axis < 0 toward the nearest of its four. */
int parity_ray_dir(const mg_bbox2 *rb, mg_vec2 p, int axis);
/* Every pair i < j of segments whose boxes overlap within pad, by a dual traversal of
 * the tree (O(n log n + k)); fn returns non-zero to stop (that value is returned). */
typedef int (*bvh_pair_fn)(size_t i, size_t j, void *user);
int bvh_pairs(const bvh *t, double pad, bvh_pair_fn fn, void *user);
/* The same pairs by testing all n (n - 1) / 2 of them (for small n: no tree). */
int seg_pairs_all(const gseg *segs, size_t n, double pad, bvh_pair_fn fn, void *user);
/* Line intervals (mg_shape_index_line) over segments, culled by tree if non-NULL, else
 * by a linear scan (for a one-off query: no tree to build). */
typedef struct line_src {
    const gseg *segs;
    size_t n;
    const bvh *tree;
    double tol;
    mg_bbox2 bb; /* of all segments */
} line_src;
mg_status line_query(const line_src *src, mg_vec2 p, mg_vec2 d, double t0, double t1, mg_ivals *out,
                     mg_error *err);
/* Signed distance to a valid shape's segments (even-odd sign; negative inside). */
double bvh_sdf(const bvh *t, mg_vec2 p, mg_vec2 *grad);

/* ---- ray parity by bands (parity.c): bvh_parity's answers without a tree walk ---- */
typedef struct pg_box { double lo, hi, alo, ahi; } pg_box; /* across the band, along the rays */
typedef struct pgrid {
    const gseg *segs;
    size_t n;
    mg_bbox2 bb;                /* of all segments: where the rays end */
    int32_t nb[2];              /* bands across x (k = 0) and across y (k = 1) */
    double lo[2], inv[2];       /* band of c: floor((c - lo[k]) * inv[k]), clamped */
    int32_t *start[2], *items[2]; /* per band: segment indices items[start[b] .. start[b + 1]) */
    pg_box *boxes[2];             /* and their boxes */
    void *blk[2];                 /* the one allocation holding start, items, boxes */
} pgrid;
mg_status pgrid_build(pgrid *g, const gseg *segs, size_t n, mg_error *err);
/* With at most about per_seg (1 .. 12) entries per segment and axis (fewer, wider
 * bands: less memory, longer scans; the answers are the same). */
mg_status pgrid_build_sized(pgrid *g, const gseg *segs, size_t n, size_t per_seg, mg_error *err);
void pgrid_free(pgrid *g);
/* out[q][t] = bvh_parity(tree over segs, p[q], axis, t) for q, t in {0, 1}. */
void pgrid_parity2(const pgrid *g, const mg_vec2 p[2], int axis, int out[2][2]);
/* bvh_parity(tree over segs, p, axis, -1) and bvh_within_witness(tree, p, r, -1, wit):
 * the same answers from the bands. */
int pgrid_parity(const pgrid *g, mg_vec2 p, int axis);
bool pgrid_any_within(const pgrid *g, mg_vec2 p, double r, size_t *wit);
/* Are the bands so full (many long or stacked segments) that a tree walk is cheaper? */
bool pgrid_crowded(const pgrid *g);
/* Distance from p to the nearest segment other than skip[0 .. nskip), or r when none
 * is closer than r. */
double pgrid_clearance(const pgrid *g, mg_vec2 p, double r, const size_t *skip, size_t nskip);

/* ---- arrangement ---- */
/* Classification of one group of coincident pieces. rep is the representative
 * piece; members[] are the pieces of the group with dir[k] = +1 when oriented like
 * rep, -1 when reversed. Returns +1 to keep rep as is, -1 to keep it reversed, 0 to
 * drop it. */
typedef struct arr_ctx arr_ctx;
typedef int (*arr_classify_fn)(const arr_ctx *A, const gseg *rep, const size_t *members,
                               const int *dir, size_t nmem, void *user);

struct arr_ctx {
    gseg *pieces;
    size_t npieces;
    pgrid parity; /* over pieces (built only when arr_run is asked for it) */
    double tol;
};

/* Split all segments at all mutual intersections, group coincident pieces, classify
 * each group and stitch the kept pieces into loops (appended to out). */
mg_status arr_run(const gseg *segs, size_t n, double tol, arr_classify_fn fn, void *user,
                  bool need_index, mg_shape *out, mg_error *err);
/* Even-odd parity of points p[0], p[1] with respect to the pieces tagged 0 and those
 * tagged 1: out[q][tag]. */
void arr_parity2(const arr_ctx *A, const mg_vec2 p[2], int axis, int out[2][2]);
/* Side probe points of a piece at distance delta: left and right of its point at
 * parameter at (0.5: the midpoint); *axis gets the ray axis to use (the one most
 * transversal to the piece). */
void arr_probes(const gseg *rep, double at, double delta, mg_vec2 *left, mg_vec2 *right, int *axis);

/* Merge collinear lines and co-circular arcs of a stitched loop; returns the new
 * vertex count. */
size_t arr_simplify_loop(mg_vertex *v, size_t n, double tol);

/* Nesting-depth parity of every loop of non-crossing loops (odd[i] = 1: inside an odd
 * number of others), from a point of each loop clear of the other loops, by the tree t
 * over their segments g (g[k].loop set). False if some loop has no such point. */
bool loops_depth_parity(const gseg *g, size_t ng, const bvh *t, double tol, size_t nloops,
                        unsigned char *odd);

/* Segments of a shape with every loop re-oriented by its nesting depth (outer CCW,
 * holes CW; for hand-built shapes without crossings); gseg.loop = loop index. S is
 * g2_scale_of_loops of the shape (the caller has it). With tree non-NULL, *tree gets a
 * BVH over the new segments (*out + the old *n). */
mg_status shape_oriented_segs(const mg_shape *s, int tag, double S, gseg **out, size_t *n, size_t *cap,
                              bvh *tree, mg_error *err);

/* CSG evaluation to a bounded shape or the complement of one (*neg). */
mg_status csg_eval_signed(const mg_csg *c, mg_shape *out, bool *neg, mg_error *err);

#endif
