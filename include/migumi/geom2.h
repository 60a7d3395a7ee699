/* migumi geom2 — the exact 2D kernel: closed loops of lines and circular arcs in
 * vertex-bulge form, shapes (sets of loops), 2D CSG expression trees, and the
 * operations on them (distance, intersection, offset, booleans, morphology).
 *
 * Conventions
 *  - A loop is a closed list of vertices (x, y, bulge). Segment i runs from v[i] to
 *    v[(i+1) % n]; its shape is set by v[i].bulge: 0 = straight, otherwise
 *    bulge = tan(theta/4) with theta the signed sweep (+ = counter-clockwise arc).
 *    This is the MiGumi / CavalierContours convention.
 *  - A shape is a set of loops without crossings: outer loops counter-clockwise,
 *    holes clockwise, any nesting depth (normalised output of every operation).
 *  - Units are whatever the caller uses (migumi uses millimetres).
 *  - SDF sign: negative inside, positive outside. */
#ifndef MIGUMI_GEOM2_H
#define MIGUMI_GEOM2_H

#include "migumi/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mg_vertex { double x, y, bulge; } mg_vertex;

typedef struct mg_loop {
    mg_vertex *v;
    size_t n;
} mg_loop;

typedef struct mg_shape {
    mg_loop *loops;
    size_t n;
} mg_shape;

typedef struct mg_bbox2 { double minx, miny, maxx, maxy; } mg_bbox2; /* empty: min > max */

/* ---- loops and shapes: memory ---- */
mg_status mg_loop_init(mg_loop *l, size_t n, mg_error *err); /* n zeroed vertices */
mg_status mg_loop_copy(mg_loop *dst, const mg_loop *src, mg_error *err);
void mg_loop_free(mg_loop *l);
void mg_shape_free(mg_shape *s);
mg_status mg_shape_copy(mg_shape *dst, const mg_shape *src, mg_error *err);
/* The same loops with the same vertices, bit for bit (not geometric equality: a loop
 * started elsewhere or a vertex moved by an ulp differs). */
bool mg_shape_identical(const mg_shape *a, const mg_shape *b);
/* Append a copy of l to s. */
mg_status mg_shape_add_loop(mg_shape *s, const mg_loop *l, mg_error *err);

/* ---- 2D CSG expression trees (a profile as written by the user) ----
 * Leaves are loops (every primitive and transform is lowered to a loop by the
 * language front end). DIFFERENCE is kids[0] minus the union of kids[1..].
 * COMPLEMENT has one kid. The morphology nodes have one kid and use `amount`:
 * OFFSET by signed distance, ERODE/DILATE/OPEN/CLOSE by radius. */
typedef enum mg_csg_kind {
    MG_CSG_LOOP = 0,
    MG_CSG_UNION,
    MG_CSG_INTERSECTION,
    MG_CSG_DIFFERENCE,
    MG_CSG_XOR,
    MG_CSG_COMPLEMENT,
    MG_CSG_OFFSET,
    MG_CSG_ERODE,
    MG_CSG_DILATE,
    MG_CSG_OPEN,
    MG_CSG_CLOSE
} mg_csg_kind;

typedef struct mg_csg {
    mg_csg_kind kind;
    mg_loop loop;          /* MG_CSG_LOOP */
    struct mg_csg **kids;  /* operators */
    size_t nkids;
    double amount;         /* morphology distance/radius */
    int line, col;         /* source location (0 = unknown), for error messages */
} mg_csg;

mg_csg *mg_csg_new(mg_csg_kind kind);
mg_csg *mg_csg_new_loop(const mg_vertex *v, size_t n); /* copies v; NULL on OOM */
mg_status mg_csg_add_kid(mg_csg *parent, mg_csg *kid, mg_error *err); /* takes ownership */
mg_csg *mg_csg_clone(const mg_csg *c);
void mg_csg_free(mg_csg *c);
const char *mg_csg_kind_name(mg_csg_kind k); /* "loop", "union", ..., "close" */
/* Structural equality with every number within tol. */
bool mg_csg_equal(const mg_csg *a, const mg_csg *b, double tol);
/* Rewrite a tree into the canonical form every reader produces (so that writing and
 * reading back, in .mxg or MiGumi JSON, gives an equal tree): a union operand of a
 * difference's subtrahends is spliced in (a - union(b, c) = a - b - c) and xor(a, b)
 * becomes union(a - b, b - a). Geometry is unchanged. Returns the new root (c is
 * consumed); NULL on allocation failure (c is freed). */
mg_csg *mg_csg_normalize(mg_csg *c);
/* Total number of leaf vertices. */
size_t mg_csg_vertex_count(const mg_csg *c);
/* Bounding box of a loop, arcs included (exact). */
mg_bbox2 mg_loop_bbox(const mg_loop *l);
/* Conservative bounding box of a tree (exact for leaves, unions and difference
 * minuends; a complement has an unbounded box: returns inf extents). */
mg_bbox2 mg_csg_bbox(const mg_csg *c);
/* Apply p -> A p + t to every leaf (bulges negate when det A < 0). Only similarity
 * transforms keep arcs circular: fails with MG_ERR_INPUT if A is not a rotation /
 * reflection times a uniform scale and the tree has an arc. Morphology amounts scale. */
mg_status mg_csg_transform(mg_csg *c, const double A[2][2], mg_vec2 t, mg_error *err);

/* Arc geometry of segment (a -> b, bulge). */
typedef struct mg_arc { mg_vec2 c; double r; double a0, sweep; } mg_arc;
bool mg_seg_arc(mg_vertex a, mg_vertex b, mg_arc *out); /* false for a straight segment */

/* ==== The kernel proper (src/geom2/): see docs/geometry.md ==================== */

/* A segment with its arc geometry computed once (src/geom2/seg.c): the prepared form
 * every kernel query works on. Arcs flatter than the kernel tolerance are lines. */
typedef struct mg_seg {
    mg_vec2 a, b;     /* end points */
    double bulge;     /* 0 for a line */
    int arc;          /* 1 for a circular arc */
    mg_vec2 c;        /* arc centre */
    double r;         /* arc radius */
    double a0, sweep; /* arc start angle and signed sweep (+ = counter-clockwise) */
    mg_bbox2 bb;      /* exact bounding box */
    int tag;          /* operand id (kernel bookkeeping) */
    int loop;         /* loop index in the source shape */
} mg_seg;
/* Segment a -> b with the given bulge (a bulge that gives no finite circle is a line). */
void mg_seg_make(mg_seg *s, mg_vec2 a, mg_vec2 b, double bulge);
double mg_seg_length(const mg_seg *s);
/* Point and unit tangent (direction of travel) at parameter t in [0, 1] (arcs: the
 * fraction of the sweep). */
mg_vec2 mg_seg_point(const mg_seg *s, double t);
mg_vec2 mg_seg_tangent(const mg_seg *s, double t);
/* Distance from p to the segment; the closest point in *q (may be NULL). No
 * trigonometry for arcs of at most a half turn. */
double mg_seg_nearest(const mg_seg *s, mg_vec2 p, mg_vec2 *q);
/* Parameters t (at most 2, returned count) where the line p + t dir meets the segment,
 * tangencies counted once. End points on the line are found within a relative slack
 * (a query may get an extra parameter, never miss one). No trigonometry. */
int mg_seg_line_hits(const mg_seg *s, mg_vec2 p, mg_vec2 dir, double t[2]);

/* Area (signed: + for CCW), perimeter, orientation. */
double mg_loop_signed_area(const mg_loop *l);
double mg_loop_perimeter(const mg_loop *l);
double mg_shape_area(const mg_shape *s);
double mg_shape_perimeter(const mg_shape *s);
mg_bbox2 mg_shape_bbox(const mg_shape *s);
/* Number of vertices over all loops. */
size_t mg_shape_vertex_count(const mg_shape *s);

/* Exact signed distance to the boundary of s (negative inside), and its gradient. */
double mg_shape_sdf(const mg_shape *s, mg_vec2 p, mg_vec2 *grad);
bool mg_shape_contains(const mg_shape *s, mg_vec2 p);

/* Min/max pseudo-SDF of a CSG tree evaluated leaf by leaf (exact sign, distances only
 * near the boundary). Morphology nodes are evaluated exactly via the kernel. */
double mg_csg_pseudo_sdf(const mg_csg *c, mg_vec2 p);

/* Every operation below writes *out (an empty shape on failure) only after it has
 * read its inputs, so out may be the same object as an input; the input's old loops
 * are then not freed (keep a copy of the struct to free them). */

/* Normalise arbitrary input loops (either orientation, even-odd rule) into a shape. */
mg_status mg_shape_from_loops(const mg_loop *loops, size_t n, mg_shape *out, mg_error *err);
/* Convert a whole CSG tree (booleans and morphology) into one clean shape. */
mg_status mg_csg_eval(const mg_csg *c, mg_shape *out, mg_error *err);

typedef enum mg_boolop { MG_BOOL_UNION, MG_BOOL_INTERSECTION, MG_BOOL_DIFFERENCE, MG_BOOL_XOR } mg_boolop;
mg_status mg_shape_boolean(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err);
mg_status mg_shape_offset(const mg_shape *s, double d, mg_shape *out, mg_error *err);
mg_status mg_shape_erode(const mg_shape *s, double r, mg_shape *out, mg_error *err);
mg_status mg_shape_dilate(const mg_shape *s, double r, mg_shape *out, mg_error *err);
mg_status mg_shape_open(const mg_shape *s, double r, mg_shape *out, mg_error *err);
mg_status mg_shape_close(const mg_shape *s, double r, mg_shape *out, mg_error *err);
/* The bit centre's path: the boundary loops of erode(s, r). */
mg_status mg_shape_mill_path(const mg_shape *s, double r, mg_shape *out, mg_error *err);
/* Validity of a normalised shape: at least 2 vertices per loop, finite values,
 * |bulge| <= 1, no zero-length segment, no crossing or overlapping segments, every
 * loop oriented by its nesting depth (even depth CCW, odd depth CW). tol <= 0 picks
 * the kernel's default (1e-9 times the shape's scale). On failure writes a reason
 * into why (if non-NULL). */
bool mg_shape_is_valid(const mg_shape *s, double tol, char *why, size_t whycap);

/* ---- constructors and maps (src/geom2/shape_util.c) ---- */
/* The rectangle [x0, x1] x [y0, y1] (empty when degenerate). */
mg_status mg_shape_rect(double x0, double y0, double x1, double y1, mg_shape *out, mg_error *err);
/* A simple polygon of n points, either orientation (empty when its area is 0). */
mg_status mg_shape_polygon(const mg_vec2 *pts, size_t n, mg_shape *out, mg_error *err);
/* The circle of radius r about the origin (two half-circle arcs). */
mg_status mg_shape_circle(double r, mg_shape *out, mg_error *err);
/* p -> A p + t of every loop; arcs kept when A is a similarity, otherwise flattened to
 * chord error tol (<= 0: 1e-3) with interior vertices on the area-preserving radius;
 * orientation fixed when det A < 0. */
mg_status mg_shape_affine(const mg_shape *s, const double A[2][2], mg_vec2 t, double tol,
                          mg_shape *out, mg_error *err);
/* In place: *acc = *acc op b (acc keeps its old value on failure). */
mg_status mg_shape_boolean_into(mg_shape *acc, const mg_shape *b, mg_boolop op, mg_error *err);
/* A CSG tree of a normalised shape: outer loops unioned, holes subtracted (NULL: OOM). */
mg_csg *mg_shape_to_csg(const mg_shape *s);

/* ---- 1D interval sets (src/geom2/ivals.c): sorted, disjoint, closed ---- */
typedef struct mg_ivals {
    double *t;   /* 2 * n values: [t[2i], t[2i+1]] */
    size_t n, cap;
} mg_ivals;
/* A prepared shape for many point and line queries: the segments with their arc
 * geometry cached (mg_seg) and a BVH over them, O(log n) per point query instead of
 * O(n), no allocation and no trigonometry per query. The shape is copied; even-odd
 * rule as mg_shape_sdf. Queries are thread-safe (the index is read-only). */
typedef struct mg_shape_index mg_shape_index;
mg_status mg_shape_index_new(const mg_shape *s, mg_shape_index **out, mg_error *err);
void mg_shape_index_free(mg_shape_index *ix);
/* The indexed copy of the shape, its exact bounding box (empty: min > max), its
 * segments (arcs of more than a half turn split in two) and the tolerance the queries
 * use (1e-9 times the shape's scale). */
const mg_shape *mg_shape_index_shape(const mg_shape_index *ix);
mg_bbox2 mg_shape_index_bbox(const mg_shape_index *ix);
const mg_seg *mg_shape_index_segs(const mg_shape_index *ix, size_t *n);
double mg_shape_index_tol(const mg_shape_index *ix);
/* Exact signed distance (negative inside) and its gradient; INFINITY when empty. */
double mg_shape_index_sdf(const mg_shape_index *ix, mg_vec2 p, mg_vec2 *grad);
/* Even-odd membership; a point on the boundary may go either way (use
 * mg_shape_index_sdf <= tol for the closed shape). */
bool mg_shape_index_contains(const mg_shape_index *ix, mg_vec2 p);
/* Witness: the distance from p to the boundary (INFINITY when empty), the closest
 * boundary point in *point and the shape's outward unit normal there in *normal (the
 * SDF gradient; at a corner the direction from the corner to p, turned out of the
 * shape). Either pointer may be NULL. */
double mg_shape_index_nearest(const mg_shape_index *ix, mg_vec2 p, mg_vec2 *point, mg_vec2 *normal);
/* Exact intervals of the line p + t d inside the closed shape (boundary included, so a
 * line along an edge gets that edge's interval), clipped to [t0, t1] (infinite bounds
 * allowed). Only out grows; d must not be zero. */
mg_status mg_shape_index_line(const mg_shape_index *ix, mg_vec2 p, mg_vec2 d, double t0, double t1,
                              mg_ivals *out, mg_error *err);


typedef enum mg_ivop { MG_IV_UNION, MG_IV_INTER, MG_IV_DIFF, MG_IV_XOR } mg_ivop;
void mg_ivals_free(mg_ivals *s);
static inline void mg_ivals_clear(mg_ivals *s) { s->n = 0; }
/* Append [a, b] (a <= b, not before the last interval; touching ones merge). */
mg_status mg_ivals_push(mg_ivals *s, double a, double b, mg_error *err);
mg_status mg_ivals_copy(const mg_ivals *a, mg_ivals *out, mg_error *err);
/* out = a op b (out must differ from a and b). */
mg_status mg_ivals_combine(const mg_ivals *a, const mg_ivals *b, mg_ivop op, mg_ivals *out, mg_error *err);
/* out = points covered by at least two of the sets. */
mg_status mg_ivals_atleast2(const mg_ivals *const *sets, size_t n, mg_ivals *out, mg_error *err);
double mg_ivals_length(const mg_ivals *s);
/* Intervals of the 2D line p + t d inside a shape (any t; closed shape). The same code
 * as mg_shape_index_line over a linear scan: for many lines, prepare the shape. */
mg_status mg_shape_line(const mg_shape *s, mg_vec2 p, mg_vec2 d, mg_ivals *out, mg_error *err);

/* Sampling by arc length (src/geom2/sample.c). Points spaced at most `spacing` apart
 * along every loop (each segment gets ceil(len/spacing) samples, at segment-parameter
 * midpoints t = (k + 0.5)/m), with the outward unit normal (pointing out of the
 * shape's interior) and the segment they lie on. */
typedef struct mg_sample {
    mg_vec2 p;       /* point on the boundary */
    mg_vec2 normal;  /* outward unit normal */
    size_t loop;     /* loop index in the shape */
    size_t seg;      /* segment index (starting vertex) in that loop */
    double t;        /* segment parameter in [0, 1] (arc: fraction of the sweep) */
    double ds;       /* arc length this sample stands for */
} mg_sample;
mg_status mg_shape_sample(const mg_shape *s, double spacing, mg_sample **out, size_t *n, mg_error *err);
/* Derivatives of a sample point w.r.t. its segment's parameters (ax, ay, bx, by, bulge):
 * dp[k] = d p / d param_k, for the optimiser's chain rule. */
void mg_sample_point_derivs(mg_vertex a, mg_vertex b, double t, mg_vec2 dp[5]);

#ifdef __cplusplus
}
#endif
#endif
