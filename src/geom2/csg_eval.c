/* Evaluation of a 2D CSG tree into one clean shape.
 *
 * Every node evaluates to a bounded shape S or to the complement of one (neg):
 *   union:        S1 | ~S2 = ~(S2 - S1),     ~S1 | ~S2 = ~(S1 & S2)
 *   intersection: S1 & ~S2 = S1 - S2,        ~S1 & ~S2 = ~(S1 | S2)
 *   difference:   A - B = A & ~B
 *   xor:          ~S1 ^ S2 = ~(S1 ^ S2)
 *   morphology:   erode(~S) = ~dilate(S), open(~S) = ~close(S), offset(~S, d) = ~offset(S, -d)
 * A complement left at the root is an unbounded profile: MG_ERR_INPUT.
 *
 * Size budget: booleans can multiply vertex counts (a chain of 30 xors of rotated squares
 * doubles at every step), so every operation is checked before it runs against a
 * worst-case estimate of its output (every pair of segments crossing twice) and after it
 * runs against the vertex limit, and the evaluation as a whole against a work limit; the
 * error names the operation and its place in the source. Limits: docs/reliability.md. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdlib.h>

typedef struct sval {
    mg_shape s;
    bool neg;
} sval;

/* Vertices any one intermediate or final shape of a profile may have. */
#define CSG_MAX_VERTICES 100000u
/* Worst-case vertex estimate an operation may have before it runs. */
#define CSG_MAX_ESTIMATE 10000000.0
/* Vertices of operands and results, over a whole evaluation. */
#define CSG_MAX_WORK 250000u

typedef struct budget {
    size_t work;
} budget;

static mg_status over_budget(const mg_csg *c, const char *what, double n, double limit, mg_error *err)
{
    return mg_fail(err, MG_ERR_INPUT, NULL, c ? c->line : 0, c ? c->col : 0,
                   "profile too complex: %s at this %s: %.0f vertices, more than the limit of %.0f",
                   what, mg_csg_kind_name(c ? c->kind : MG_CSG_UNION), n, limit);
}

/* Before a boolean of a and b: the worst case of its output and the work so far. */
static mg_status budget_before(budget *b, const mg_csg *c, const mg_shape *x, const mg_shape *y, mg_error *err)
{
    double na = (double)mg_shape_vertex_count(x), nb = (double)mg_shape_vertex_count(y);
    double est = na + nb + 2.0 * na * nb;
    if (est > CSG_MAX_ESTIMATE && na + nb > CSG_MAX_VERTICES / 4)
        return over_budget(c, "worst-case size of the result", est, CSG_MAX_ESTIMATE, err);
    b->work += (size_t)(na + nb);
    if (b->work > CSG_MAX_WORK)
        return over_budget(c, "work of the evaluation (operands and results of every operation) exceeded", (double)b->work, (double)CSG_MAX_WORK, err);
    return MG_OK;
}

/* After an operation: its result within the vertex limit. */
static mg_status budget_after(budget *b, const mg_csg *c, const mg_shape *r, mg_error *err)
{
    size_t n = mg_shape_vertex_count(r);
    b->work += n;
    if (n > CSG_MAX_VERTICES)
        return over_budget(c, "size of the result", (double)n, (double)CSG_MAX_VERTICES, err);
    if (b->work > CSG_MAX_WORK)
        return over_budget(c, "work of the evaluation (operands and results of every operation) exceeded", (double)b->work, (double)CSG_MAX_WORK, err);
    return MG_OK;
}

static mg_status sv_bool(sval *acc, sval *k, mg_boolop op, budget *bu, const mg_csg *c, mg_error *err)
{
    mg_shape r = {0};
    mg_status st = budget_before(bu, c, &acc->s, &k->s, err);
    if (st != MG_OK)
        return st;
    bool neg = false;
    const mg_shape *A = &acc->s, *B = &k->s;
    switch (op) {
    case MG_BOOL_UNION:
        if (!acc->neg && !k->neg)
            st = mg_shape_boolean(A, B, MG_BOOL_UNION, &r, err);
        else if (!acc->neg && k->neg)
            st = mg_shape_boolean(B, A, MG_BOOL_DIFFERENCE, &r, err), neg = true;
        else if (acc->neg && !k->neg)
            st = mg_shape_boolean(A, B, MG_BOOL_DIFFERENCE, &r, err), neg = true;
        else
            st = mg_shape_boolean(A, B, MG_BOOL_INTERSECTION, &r, err), neg = true;
        break;
    case MG_BOOL_INTERSECTION:
        if (!acc->neg && !k->neg)
            st = mg_shape_boolean(A, B, MG_BOOL_INTERSECTION, &r, err);
        else if (!acc->neg && k->neg)
            st = mg_shape_boolean(A, B, MG_BOOL_DIFFERENCE, &r, err);
        else if (acc->neg && !k->neg)
            st = mg_shape_boolean(B, A, MG_BOOL_DIFFERENCE, &r, err);
        else
            st = mg_shape_boolean(A, B, MG_BOOL_UNION, &r, err), neg = true;
        break;
    case MG_BOOL_XOR:
        st = mg_shape_boolean(A, B, MG_BOOL_XOR, &r, err);
        neg = acc->neg != k->neg;
        break;
    case MG_BOOL_DIFFERENCE:
        return mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0, "difference is lowered to intersection");
    }
    if (st == MG_OK)
        st = budget_after(bu, c, &r, err);
    if (st != MG_OK) {
        mg_shape_free(&r);
        return st;
    }
    mg_shape_free(&acc->s);
    acc->s = r;
    acc->neg = neg;
    return MG_OK;
}

static mg_status eval_rec(const mg_csg *c, sval *out, budget *bu, mg_error *err);

static mg_status eval_kids(const mg_csg *c, mg_boolop op, sval *out, budget *bu, mg_error *err)
{
    out->s.loops = NULL;
    out->s.n = 0;
    out->neg = false;
    if (c->nkids == 0) {
        /* empty union/xor: nothing; empty intersection: treated as nothing too */
        return MG_OK;
    }
    mg_status st = eval_rec(c->kids[0], out, bu, err);
    if (st != MG_OK)
        return st;
    for (size_t i = 1; i < c->nkids; i++) {
        sval k;
        st = eval_rec(c->kids[i], &k, bu, err);
        if (st != MG_OK)
            return st;
        if (c->kind == MG_CSG_DIFFERENCE)
            k.neg = !k.neg;
        st = sv_bool(out, &k, op, bu, c, err);
        mg_shape_free(&k.s);
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

static mg_status eval_rec(const mg_csg *c, sval *out, budget *bu, mg_error *err)
{
    out->s.loops = NULL;
    out->s.n = 0;
    out->neg = false;
    if (!c)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "missing CSG node");
    mg_status st = MG_OK;
    switch (c->kind) {
    case MG_CSG_LOOP:
        if (c->loop.n > CSG_MAX_VERTICES)
            return over_budget(c, "size", (double)c->loop.n, (double)CSG_MAX_VERTICES, err);
        st = mg_shape_from_loops(&c->loop, 1, &out->s, err);
        break;
    case MG_CSG_UNION:
        st = eval_kids(c, MG_BOOL_UNION, out, bu, err);
        break;
    case MG_CSG_INTERSECTION:
    case MG_CSG_DIFFERENCE:
        st = eval_kids(c, MG_BOOL_INTERSECTION, out, bu, err);
        break;
    case MG_CSG_XOR:
        st = eval_kids(c, MG_BOOL_XOR, out, bu, err);
        break;
    case MG_CSG_COMPLEMENT:
        if (c->nkids != 1)
            return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col, "complement takes one operand");
        st = eval_rec(c->kids[0], out, bu, err);
        out->neg = !out->neg;
        break;
    case MG_CSG_OFFSET:
    case MG_CSG_ERODE:
    case MG_CSG_DILATE:
    case MG_CSG_OPEN:
    case MG_CSG_CLOSE: {
        if (c->nkids != 1)
            return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col, "%s takes one operand",
                           mg_csg_kind_name(c->kind));
        double a = c->amount;
        if (!isfinite(a) || (c->kind != MG_CSG_OFFSET && a < 0))
            return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col,
                           "%s amount must be finite%s (got %g)", mg_csg_kind_name(c->kind),
                           c->kind == MG_CSG_OFFSET ? "" : " and >= 0", a);
        sval k;
        st = eval_rec(c->kids[0], &k, bu, err);
        if (st != MG_OK) {
            mg_shape_free(&k.s);
            return st;
        }
        mg_csg_kind kind = c->kind;
        if (k.neg) {
            /* morphology of a complement is the complement of the dual morphology */
            if (kind == MG_CSG_OFFSET)
                a = -a;
            else if (kind == MG_CSG_ERODE)
                kind = MG_CSG_DILATE;
            else if (kind == MG_CSG_DILATE)
                kind = MG_CSG_ERODE;
            else if (kind == MG_CSG_OPEN)
                kind = MG_CSG_CLOSE;
            else
                kind = MG_CSG_OPEN;
        }
        switch (kind) {
        case MG_CSG_OFFSET: st = mg_shape_offset(&k.s, a, &out->s, err); break;
        case MG_CSG_ERODE: st = mg_shape_erode(&k.s, a, &out->s, err); break;
        case MG_CSG_DILATE: st = mg_shape_dilate(&k.s, a, &out->s, err); break;
        case MG_CSG_OPEN: st = mg_shape_open(&k.s, a, &out->s, err); break;
        default: st = mg_shape_close(&k.s, a, &out->s, err); break;
        }
        out->neg = k.neg;
        mg_shape_free(&k.s);
        if (st == MG_OK)
            st = budget_after(bu, c, &out->s, err);
        break;
    }
    default:
        return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col, "unknown CSG node kind %d", (int)c->kind);
    }
    if (st != MG_OK) {
        mg_shape_free(&out->s);
        if (err && err->line == 0 && c->line > 0) {
            err->line = c->line;
            err->col = c->col;
        }
    }
    return st;
}

mg_status csg_eval_signed(const mg_csg *c, mg_shape *out, bool *neg, mg_error *err)
{
    sval v;
    budget bu = {0};
    mg_status st = eval_rec(c, &v, &bu, err);
    *out = v.s;
    *neg = v.neg;
    return st;
}

mg_status mg_csg_eval(const mg_csg *c, mg_shape *out, mg_error *err)
{
    bool neg = false;
    out->loops = NULL;
    out->n = 0;
    mg_status st = csg_eval_signed(c, out, &neg, err);
    if (st != MG_OK)
        return st;
    if (neg) {
        mg_shape_free(out);
        return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col,
                       "unbounded profile: a complement must appear under an intersection or difference");
    }
    return MG_OK;
}
