/* MXG expressions: precedence climbing with evaluation as we parse, and the numeric
 * built-in functions (trigonometry in degrees). */
#include "parse.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- degree trigonometry, exact at multiples of 30 and 45 degrees ---- */

static double reduce360(double d)
{
    double r = fmod(d, 360.0);
    if (r < 0)
        r += 360.0;
    if (r >= 360.0)
        r = 0.0;
    return r;
}

/* sin and cos of r in [0, 360); exact values at the special angles. */
static void sincos_deg(double d, double *s, double *c)
{
    static const struct { double a, s, c; } tab[] = {
        {0, 0, 1},
        {30, 0.5, 0.86602540378443864676},
        {45, 0.70710678118654752440, 0.70710678118654752440},
        {60, 0.86602540378443864676, 0.5},
        {90, 1, 0},
        {120, 0.86602540378443864676, -0.5},
        {135, 0.70710678118654752440, -0.70710678118654752440},
        {150, 0.5, -0.86602540378443864676},
        {180, 0, -1},
        {210, -0.5, -0.86602540378443864676},
        {225, -0.70710678118654752440, -0.70710678118654752440},
        {240, -0.86602540378443864676, -0.5},
        {270, -1, 0},
        {300, -0.86602540378443864676, 0.5},
        {315, -0.70710678118654752440, 0.70710678118654752440},
        {330, -0.5, 0.86602540378443864676},
    };
    double r = reduce360(d);
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++)
        if (r == tab[i].a) {
            *s = tab[i].s;
            *c = tab[i].c;
            return;
        }
    double x = r * (MG_PI / 180.0);
    *s = sin(x);
    *c = cos(x);
}

double mx_sin_deg(double d)
{
    double s = 0, c = 0;
    sincos_deg(d, &s, &c);
    return s;
}
double mx_cos_deg(double d)
{
    double s = 0, c = 0;
    sincos_deg(d, &s, &c);
    return c;
}

/* Degrees from an inverse function; results within 1e-10 of a whole degree are snapped
 * to it so that asin(0.5) is exactly 30. */
static double to_deg_snap(double rad)
{
    double d = rad * (180.0 / MG_PI);
    double r = round(d);
    if (fabs(d - r) < 1e-10)
        return r;
    return d;
}

/* ---- operators ---- */

static const char *op_text(mg_tok_kind k)
{
    switch (k) {
    case MG_TK_PLUS: return "+";
    case MG_TK_MINUS: return "-";
    case MG_TK_STAR: return "*";
    case MG_TK_SLASH: return "/";
    case MG_TK_CARET: return "^";
    default: return "?";
    }
}

static mg_status check_finite(mx_parser *p, const mx_value *v, int line, int col, const char *what)
{
    int n = v->k == MX_VEC ? v->n : 1;
    for (int i = 0; i < n; i++)
        if (!isfinite(v->v[i]))
            return mx_fail(p, line, col, "%s overflows (the result is not a finite number)", what);
    return MG_OK;
}

static mg_status binop(mx_parser *p, const mg_token *op, mx_value *a, mx_value *b, mx_value *out)
{
    mg_tok_kind k = op->kind;
    char ta[48], tb[48];
    mx_value r;
    memset(&r, 0, sizeof r);
    r.line = a->line;
    r.col = a->col;
    bool ok = true;
    if (a->k == MX_NUM && b->k == MX_NUM) {
        double x = a->v[0], y = b->v[0];
        r.k = MX_NUM;
        switch (k) {
        case MG_TK_PLUS: r.v[0] = x + y; break;
        case MG_TK_MINUS: r.v[0] = x - y; break;
        case MG_TK_STAR: r.v[0] = x * y; break;
        case MG_TK_SLASH:
            if (y == 0.0)
                return mx_fail(p, op->line, op->col, "division by zero");
            r.v[0] = x / y;
            break;
        case MG_TK_CARET:
            if (x == 0.0 && y < 0.0)
                return mx_fail(p, op->line, op->col, "0 ^ %g: division by zero", y);
            if (x < 0.0 && y != floor(y))
                return mx_fail(p, op->line, op->col,
                               "%g ^ %g is not a real number (negative base, fractional "
                               "exponent)",
                               x, y);
            r.v[0] = pow(x, y);
            break;
        default: ok = false; break;
        }
    } else if (a->k == MX_VEC && b->k == MX_VEC && a->n == b->n &&
               (k == MG_TK_PLUS || k == MG_TK_MINUS)) {
        r.k = MX_VEC;
        r.n = a->n;
        for (int i = 0; i < a->n; i++)
            r.v[i] = k == MG_TK_PLUS ? a->v[i] + b->v[i] : a->v[i] - b->v[i];
    } else if (a->k == MX_NUM && b->k == MX_VEC && k == MG_TK_STAR) {
        r.k = MX_VEC;
        r.n = b->n;
        for (int i = 0; i < b->n; i++)
            r.v[i] = a->v[0] * b->v[i];
    } else if (a->k == MX_VEC && b->k == MX_NUM && (k == MG_TK_STAR || k == MG_TK_SLASH)) {
        if (k == MG_TK_SLASH && b->v[0] == 0.0)
            return mx_fail(p, op->line, op->col, "division by zero");
        r.k = MX_VEC;
        r.n = a->n;
        for (int i = 0; i < a->n; i++)
            r.v[i] = k == MG_TK_STAR ? a->v[i] * b->v[0] : a->v[i] / b->v[0];
    } else {
        ok = false;
    }
    if (!ok) {
        mx_value_type(a, ta, sizeof ta);
        mx_value_type(b, tb, sizeof tb);
        if (a->k == MX_VEC && b->k == MX_VEC && a->n != b->n)
            return mx_fail(p, op->line, op->col, "'%s' needs vectors of the same size, got %s and %s",
                           op_text(k), ta, tb);
        return mx_fail(p, op->line, op->col, "operator '%s' cannot combine %s and %s",
                       op_text(k), ta, tb);
    }
    char what[16];
    snprintf(what, sizeof what, "'%s'", op_text(k));
    mg_status s = check_finite(p, &r, op->line, op->col, what);
    if (s != MG_OK)
        return s;
    mx_value_free(a);
    mx_value_free(b);
    *out = r;
    return MG_OK;
}

/* ---- numeric built-ins ---- */

typedef enum fn_id {
    F_SIN, F_COS, F_TAN, F_ASIN, F_ACOS, F_ATAN, F_ATAN2, F_SQRT, F_ABS, F_MIN, F_MAX,
    F_FLOOR, F_CEIL, F_ROUND, F_RAD, F_DEG, F_LEN, F_X, F_Y, F_Z
} fn_id;

static const struct {
    const char *name;
    fn_id id;
    size_t min, max; /* argument count; max 0 = unlimited */
} math_fns[] = {
    {"sin", F_SIN, 1, 1},     {"cos", F_COS, 1, 1},     {"tan", F_TAN, 1, 1},
    {"asin", F_ASIN, 1, 1},   {"acos", F_ACOS, 1, 1},   {"atan", F_ATAN, 1, 1},
    {"atan2", F_ATAN2, 2, 2}, {"sqrt", F_SQRT, 1, 1},   {"abs", F_ABS, 1, 1},
    {"min", F_MIN, 1, 0},     {"max", F_MAX, 1, 0},     {"floor", F_FLOOR, 1, 1},
    {"ceil", F_CEIL, 1, 1},   {"round", F_ROUND, 1, 1}, {"rad", F_RAD, 1, 1},
    {"deg", F_DEG, 1, 1},     {"len", F_LEN, 1, 1},     {"x", F_X, 1, 1},
    {"y", F_Y, 1, 1},         {"z", F_Z, 1, 1},
};
#define N_MATH (sizeof math_fns / sizeof math_fns[0])

static const char *const stock_fns[] = {"box", "cylinder", "extrude"};

/* Every callable name, for "did you mean" hints. */
static size_t fn_names(const char **names, size_t cap)
{
    size_t k = 0;
    for (size_t i = 0; i < N_MATH && k < cap; i++)
        names[k++] = math_fns[i].name;
    for (size_t i = 0; i < 3 && k < cap; i++)
        names[k++] = stock_fns[i];
    for (size_t i = 0; i < mx_shape_fn_count && k < cap; i++)
        names[k++] = mx_shape_fn_names[i];
    return k;
}

bool mx_is_builtin(const char *s, size_t len)
{
    if (len == 2 && memcmp(s, "pi", 2) == 0)
        return true;
    for (size_t i = 0; i < N_MATH; i++)
        if (strlen(math_fns[i].name) == len && memcmp(math_fns[i].name, s, len) == 0)
            return true;
    for (size_t i = 0; i < 3; i++)
        if (strlen(stock_fns[i]) == len && memcmp(stock_fns[i], s, len) == 0)
            return true;
    return mx_is_shape_fn(s, len);
}

static mg_status call_math(mx_parser *p, size_t fi, mx_args *args, mx_value *out)
{
    const char *fname = math_fns[fi].name;
    fn_id id = math_fns[fi].id;
    for (size_t i = 0; i < args->n; i++)
        if (args->a[i].name)
            return mx_fail(p, args->a[i].line, args->a[i].col, "%s() takes no named arguments",
                           fname);
    size_t mn = math_fns[fi].min, mx = math_fns[fi].max;
    if (args->n < mn || (mx && args->n > mx)) {
        int l = args->n > mx && mx ? args->a[mx].line : args->line;
        int c = args->n > mx && mx ? args->a[mx].col : args->col;
        if (mx == 0)
            return mx_fail(p, l, c, "%s() expects at least %zu argument%s, got %zu", fname, mn,
                           mn == 1 ? "" : "s", args->n);
        return mx_fail(p, l, c, "%s() expects %zu argument%s, got %zu", fname, mn,
                       mn == 1 ? "" : "s", args->n);
    }
    memset(out, 0, sizeof *out);
    out->k = MX_NUM;
    out->line = args->line;
    out->col = args->col;
    int L = args->line, C = args->col;
    mg_status s;
    if (id == F_LEN || id == F_X || id == F_Y || id == F_Z) {
        mx_value *v = &args->a[0].v;
        if (v->k != MX_VEC) {
            char t[48];
            mx_value_type(v, t, sizeof t);
            return mx_fail(p, v->line, v->col, "%s() expects a vector, got %s", fname, t);
        }
        if (id == F_LEN) {
            double m = 0;
            for (int i = 0; i < v->n; i++)
                m = fmax(m, fabs(v->v[i]));
            double acc = 0;
            if (m > 0)
                for (int i = 0; i < v->n; i++)
                    acc += (v->v[i] / m) * (v->v[i] / m);
            out->v[0] = m * sqrt(acc);
        } else {
            int idx = id == F_X ? 0 : id == F_Y ? 1 : 2;
            if (idx >= v->n)
                return mx_fail(p, v->line, v->col, "z() of a 2-vector");
            out->v[0] = v->v[idx];
        }
        return check_finite(p, out, L, C, "len()");
    }
    double a[2] = {0, 0};
    for (size_t i = 0; i < args->n; i++) {
        mx_value *v = &args->a[i].v;
        if (v->k != MX_NUM) {
            char t[48];
            mx_value_type(v, t, sizeof t);
            if (args->n == 1)
                return mx_fail(p, v->line, v->col, "%s() expects a number, got %s", fname, t);
            return mx_fail(p, v->line, v->col, "%s() expects numbers, argument %zu is %s", fname,
                           i + 1, t);
        }
        if (i < 2)
            a[i] = v->v[0];
    }
    double r = 0;
    switch (id) {
    case F_SIN: r = mx_sin_deg(a[0]); break;
    case F_COS: r = mx_cos_deg(a[0]); break;
    case F_TAN: {
        double sn = 0, cs = 0;
        sincos_deg(a[0], &sn, &cs);
        if (cs == 0.0)
            return mx_fail(p, L, C, "tan(%g) is undefined", a[0]);
        r = sn / cs;
        break;
    }
    case F_ASIN:
    case F_ACOS:
        if (a[0] < -1.0 || a[0] > 1.0)
            return mx_fail(p, L, C, "%s(%g) is undefined (the argument must be in [-1, 1])",
                           fname, a[0]);
        r = to_deg_snap(id == F_ASIN ? asin(a[0]) : acos(a[0]));
        break;
    case F_ATAN: r = to_deg_snap(atan(a[0])); break;
    case F_ATAN2:
        if (a[0] == 0.0 && a[1] == 0.0)
            return mx_fail(p, L, C, "atan2(0, 0) is undefined");
        r = to_deg_snap(atan2(a[0], a[1]));
        break;
    case F_SQRT:
        if (a[0] < 0)
            return mx_fail(p, L, C, "sqrt(%g): the argument is negative", a[0]);
        r = sqrt(a[0]);
        break;
    case F_ABS: r = fabs(a[0]); break;
    case F_MIN:
    case F_MAX:
        r = args->a[0].v.v[0];
        for (size_t i = 1; i < args->n; i++)
            r = id == F_MIN ? fmin(r, args->a[i].v.v[0]) : fmax(r, args->a[i].v.v[0]);
        break;
    case F_FLOOR: r = floor(a[0]); break;
    case F_CEIL: r = ceil(a[0]); break;
    case F_ROUND: r = round(a[0]); break;
    case F_RAD: r = a[0] * (MG_PI / 180.0); break;
    case F_DEG: r = a[0] * (180.0 / MG_PI); break;
    default: break;
    }
    out->v[0] = r;
    char what[24];
    snprintf(what, sizeof what, "%s()", fname);
    s = check_finite(p, out, L, C, what);
    return s;
}

static mg_status parse_call(mx_parser *p, mx_value *out)
{
    mg_token name = p->cur;
    char q[64];
    mx_quote(q, sizeof q, name.start, name.len);
    size_t fi = N_MATH;
    for (size_t i = 0; i < N_MATH; i++)
        if (strlen(math_fns[i].name) == name.len &&
            memcmp(math_fns[i].name, name.start, name.len) == 0)
            fi = i;
    bool shape = fi == N_MATH && mx_is_shape_fn(name.start, name.len);
    if (fi == N_MATH && !shape) {
        for (size_t i = 0; i < 3; i++)
            if (strlen(stock_fns[i]) == name.len && memcmp(stock_fns[i], name.start, name.len) == 0)
                return mx_fail(p, name.line, name.col,
                               "%s() describes a stock; it is only valid after 'stock'",
                               stock_fns[i]);
        if (mx_map_get(&p->symmap, name.start, name.len, NULL))
            return mx_fail(p, name.line, name.col, "%s is not a function", q);
        const char *fns[64];
        size_t nf = fn_names(fns, 64);
        const char *sug = mx_suggest(name.start, name.len, fns, nf);
        if (sug)
            return mx_fail(p, name.line, name.col, "unknown function %s (did you mean '%s'?)", q,
                           sug);
        return mx_fail(p, name.line, name.col, "unknown function %s", q);
    }
    mx_args args;
    memset(&args, 0, sizeof args);
    snprintf(args.fname, sizeof args.fname, "%.*s", (int)name.len, name.start);
    args.line = name.line;
    args.col = name.col;
    mg_status s = mx_advance(p);
    if (s == MG_OK)
        s = mx_parse_args(p, &args);
    if (s == MG_OK)
        s = shape ? mx_call_shape(p, &args, out) : call_math(p, fi, &args, out);
    mx_args_free(&args);
    if (s == MG_OK) {
        out->line = name.line;
        out->col = name.col;
    }
    return s;
}

static mg_status parse_list(mx_parser *p, mx_value *out)
{
    int L = p->cur.line, C = p->cur.col;
    mg_status s = mx_advance(p);
    mx_value r;
    memset(&r, 0, sizeof r);
    r.k = MX_LIST;
    size_t cap = 0;
    int kind = -1; /* MX_NUM or MX_VEC once known */
    while (s == MG_OK && p->cur.kind != MG_TK_RBRACKET) {
        mx_value it;
        if ((s = mx_expr(p, &it)) != MG_OK)
            break;
        char t[48];
        mx_value_type(&it, t, sizeof t);
        if (it.k != MX_NUM && it.k != MX_VEC) {
            s = mx_fail(p, it.line, it.col,
                        "a list holds numbers (a vector) or vectors (points), not %s", t);
        } else if (kind >= 0 && (int)it.k != kind) {
            s = mx_fail(p, it.line, it.col, "list mixes %s and %s",
                        kind == MX_NUM ? "numbers" : "vectors", t);
        } else if (it.k == MX_NUM && r.nitems >= 3) {
            s = mx_fail(p, it.line, it.col, "a vector has 2 or 3 components, this is the 4th");
        }
        if (s != MG_OK) {
            mx_value_free(&it);
            break;
        }
        kind = (int)it.k;
        if (it.k == MX_VEC && (s = mx_charge(p, 1, it.line, it.col)) != MG_OK) {
            mx_value_free(&it);
            break;
        }
        if (r.nitems == cap) {
            size_t nc = cap ? cap * 2 : 4;
            mx_value *ni = realloc(r.items, nc * sizeof *ni);
            if (!ni) {
                mx_value_free(&it);
                s = mg_fail(p->err, MG_ERR_NOMEM, p->file, L, C, "out of memory");
                break;
            }
            r.items = ni;
            cap = nc;
        }
        r.items[r.nitems++] = it;
        if (p->cur.kind == MG_TK_COMMA) {
            s = mx_advance(p);
        } else if (p->cur.kind != MG_TK_RBRACKET) {
            char d[80];
            mx_tok_describe(&p->cur, d, sizeof d);
            s = mx_fail(p, p->cur.line, p->cur.col, "expected ',' or ']' in a list, found %s", d);
        }
    }
    if (s == MG_OK && r.nitems == 0)
        s = mx_fail(p, L, C, "empty list");
    if (s == MG_OK && kind == MX_NUM && r.nitems < 2)
        s = mx_fail(p, L, C, "a vector has 2 or 3 components, got 1 (write the number without [ ])");
    if (s == MG_OK)
        s = mx_advance(p);
    if (s != MG_OK) {
        mx_value_free(&r);
        return s;
    }
    if (kind == MX_NUM) {
        mx_value v;
        memset(&v, 0, sizeof v);
        v.k = MX_VEC;
        v.n = (int)r.nitems;
        for (size_t i = 0; i < r.nitems; i++)
            v.v[i] = r.items[i].v[0];
        mx_value_free(&r);
        r = v;
    }
    r.line = L;
    r.col = C;
    *out = r;
    return MG_OK;
}

static mg_status parse_primary(mx_parser *p, mx_value *out)
{
    memset(out, 0, sizeof *out);
    mg_token t = p->cur;
    out->line = t.line;
    out->col = t.col;
    switch (t.kind) {
    case MG_TK_NUMBER:
        out->k = MX_NUM;
        out->v[0] = t.num;
        return mx_advance(p);
    case MG_TK_IDENT: {
        const mg_token *nx;
        mg_status s = mx_peek(p, &nx);
        if (s != MG_OK)
            return s;
        if (nx->kind == MG_TK_LPAREN)
            return parse_call(p, out);
        size_t idx = 0;
        if (mx_map_get(&p->symmap, t.start, t.len, &idx)) {
            const mx_value *sv = &p->syms[idx].val;
            size_t cost = sv->k == MX_SHAPE  ? mg_csg_vertex_count(sv->shape) + 1
                          : sv->k == MX_LIST ? sv->nitems
                                             : 0;
            mg_status cs = mx_charge(p, cost, t.line, t.col);
            if (cs != MG_OK)
                return cs;
            if (mx_value_copy(out, sv) != MG_OK)
                return mg_fail(p->err, MG_ERR_NOMEM, p->file, t.line, t.col, "out of memory");
            out->line = t.line;
            out->col = t.col;
            return mx_advance(p);
        }
        if (t.len == 2 && memcmp(t.start, "pi", 2) == 0) {
            out->k = MX_NUM;
            out->v[0] = MG_PI;
            return mx_advance(p);
        }
        char q[64];
        mx_quote(q, sizeof q, t.start, t.len);
        if (mx_is_builtin(t.start, t.len))
            return mx_fail(p, t.line, t.col, "%s is a function; call it as %.*s(...)", q,
                           (int)t.len, t.start);
        const char *sug = mx_suggest_sym(p, t.start, t.len);
        if (!sug && t.len <= 3 && mx_suggest(t.start, t.len, (const char *const[]){"pi"}, 1))
            sug = "pi";
        if (sug)
            return mx_fail(p, t.line, t.col, "unknown name %s (did you mean '%s'?)", q, sug);
        return mx_fail(p, t.line, t.col, "unknown name %s", q);
    }
    case MG_TK_LPAREN: {
        mg_status s = mx_advance(p);
        if (s == MG_OK)
            s = mx_expr(p, out);
        if (s == MG_OK && p->cur.kind != MG_TK_RPAREN) {
            char d[80];
            mx_tok_describe(&p->cur, d, sizeof d);
            s = mx_fail(p, p->cur.line, p->cur.col,
                        "expected ')' to close the '(' at %d:%d, found %s", t.line, t.col, d);
        }
        if (s == MG_OK)
            s = mx_advance(p);
        if (s != MG_OK) {
            mx_value_free(out);
            return s;
        }
        out->line = t.line;
        out->col = t.col;
        return MG_OK;
    }
    case MG_TK_LBRACKET:
        return parse_list(p, out);
    case MG_TK_STRING:
        return mx_fail(p, t.line, t.col, "a string is not a value (strings only follow 'joint', "
                                         "'japanese', 'source' and 'description')");
    default: {
        char d[80];
        mx_tok_describe(&t, d, sizeof d);
        return mx_fail(p, t.line, t.col, "expected an expression, found %s", d);
    }
    }
}

static mg_status parse_unary(mx_parser *p, mx_value *out);

static mg_status parse_power(mx_parser *p, mx_value *out)
{
    mg_status s = parse_primary(p, out);
    if (s != MG_OK)
        return s;
    if (p->cur.kind != MG_TK_CARET)
        return MG_OK;
    mg_token op = p->cur;
    mx_value rhs;
    if ((s = mx_advance(p)) != MG_OK || (s = parse_unary(p, &rhs)) != MG_OK) {
        mx_value_free(out);
        return s;
    }
    mx_value lhs = *out;
    s = binop(p, &op, &lhs, &rhs, out);
    if (s != MG_OK) {
        mx_value_free(&lhs);
        mx_value_free(&rhs);
    }
    return s;
}

static mg_status parse_unary(mx_parser *p, mx_value *out)
{
    if (++p->depth > MX_MAX_DEPTH) {
        p->depth--;
        return mx_fail(p, p->cur.line, p->cur.col, "nesting too deep (more than %d levels)",
                       MX_MAX_DEPTH);
    }
    mg_status s;
    if (p->cur.kind == MG_TK_MINUS || p->cur.kind == MG_TK_PLUS) {
        mg_token op = p->cur;
        if ((s = mx_advance(p)) == MG_OK && (s = parse_unary(p, out)) == MG_OK &&
            op.kind == MG_TK_MINUS) {
            if (out->k == MX_NUM || out->k == MX_VEC) {
                int n = out->k == MX_VEC ? out->n : 1;
                for (int i = 0; i < n; i++)
                    out->v[i] = -out->v[i];
            } else {
                char t[48];
                mx_value_type(out, t, sizeof t);
                mx_value_free(out);
                s = mx_fail(p, op.line, op.col, "unary '-' cannot negate %s", t);
            }
        } else if (s == MG_OK && out->k != MX_NUM && out->k != MX_VEC) {
            char t[48];
            mx_value_type(out, t, sizeof t);
            mx_value_free(out);
            s = mx_fail(p, op.line, op.col, "unary '+' cannot apply to %s", t);
        }
        if (s == MG_OK) {
            out->line = op.line;
            out->col = op.col;
        }
    } else {
        s = parse_power(p, out);
    }
    p->depth--;
    return s;
}

static mg_status parse_term(mx_parser *p, mx_value *out)
{
    mg_status s = parse_unary(p, out);
    while (s == MG_OK && (p->cur.kind == MG_TK_STAR || p->cur.kind == MG_TK_SLASH)) {
        mg_token op = p->cur;
        mx_value rhs, lhs = *out;
        memset(out, 0, sizeof *out);
        if ((s = mx_advance(p)) != MG_OK || (s = parse_unary(p, &rhs)) != MG_OK) {
            mx_value_free(&lhs);
            return s;
        }
        if ((s = binop(p, &op, &lhs, &rhs, out)) != MG_OK) {
            mx_value_free(&lhs);
            mx_value_free(&rhs);
        }
    }
    return s;
}

mg_status mx_expr(mx_parser *p, mx_value *out)
{
    memset(out, 0, sizeof *out);
    mg_status s = parse_term(p, out);
    while (s == MG_OK && (p->cur.kind == MG_TK_PLUS || p->cur.kind == MG_TK_MINUS)) {
        mg_token op = p->cur;
        mx_value rhs, lhs = *out;
        memset(out, 0, sizeof *out);
        if ((s = mx_advance(p)) != MG_OK || (s = parse_term(p, &rhs)) != MG_OK) {
            mx_value_free(&lhs);
            return s;
        }
        if ((s = binop(p, &op, &lhs, &rhs, out)) != MG_OK) {
            mx_value_free(&lhs);
            mx_value_free(&rhs);
        }
    }
    return s;
}
