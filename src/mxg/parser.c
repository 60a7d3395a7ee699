/* MXG statements and lowering to the joint model (docs/mxg-language.md). */
#include "parse.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MM_PER_IN 25.4

typedef struct st_pos { int line, col; } st_pos;

typedef struct stp {
    mx_parser p;
    mg_joint *j;
    double unit; /* mm per file unit */
    st_pos units_at, tool_at, joint_at, assembly_at, allow_at;
    bool geometry_seen;
    mx_map parts;
    st_pos *part_at;   /* per part: name token */
    st_pos *state_at;  /* per state: key expression */
    size_t capparts, capstates, capparams;
    const mg_override *ov;
    size_t nov;
    bool *ov_used;
} stp;

static const char *const top_words[] = {"units", "tool", "param", "let", "joint", "part", "assembly", "allow"};

static mg_status nomem(stp *s)
{
    return mg_fail(s->p.err, MG_ERR_NOMEM, s->p.file, s->p.cur.line, s->p.cur.col, "out of memory");
}

static mg_status found_err(stp *s, const char *expected)
{
    char d[80];
    mx_tok_describe(&s->p.cur, d, sizeof d);
    return mx_fail(&s->p, s->p.cur.line, s->p.cur.col, "expected %s, found %s", expected, d);
}

/* cur must be the word; advance past it. */
static mg_status expect_word(stp *s, const char *word)
{
    if (!mx_is_ident(&s->p.cur, word)) {
        char e[64];
        snprintf(e, sizeof e, "'%s'", word);
        return found_err(s, e);
    }
    return mx_advance(&s->p);
}

static mg_status skip_semis(stp *s)
{
    mg_status st = MG_OK;
    while (st == MG_OK && s->p.cur.kind == MG_TK_SEMI)
        st = mx_advance(&s->p);
    return st;
}

static char *dup_tok(const mg_token *t)
{
    char *r = malloc(t->len + 1);
    if (r) {
        memcpy(r, t->start, t->len);
        r[t->len] = '\0';
    }
    return r;
}

/* "unknown WHAT 'word' (did you mean 'x'?)", or "... (expected EXPECTED)" without a hint. */
static mg_status unknown_word(stp *s, const char *what, const char *where,
                              const char *const *cands, size_t n, const char *expected)
{
    mx_parser *p = &s->p;
    char q[64];
    mx_quote(q, sizeof q, p->cur.start, p->cur.len);
    const char *sug = mx_suggest(p->cur.start, p->cur.len, cands, n);
    if (sug)
        return mx_fail(p, p->cur.line, p->cur.col, "unknown %s %s%s (did you mean '%s'?)", what,
                       q, where, sug);
    return mx_fail(p, p->cur.line, p->cur.col, "unknown %s %s%s (expected %s)", what, q, where,
                   expected);
}

/* ---- typed expression helpers ---- */

/* Evaluate the next expression into v, noting its position in *at when at is given. */
static mg_status eval_at(stp *s, mx_value *v, st_pos *at)
{
    mg_status st = mx_expr(&s->p, v);
    if (st == MG_OK && at) {
        at->line = v->line;
        at->col = v->col;
    }
    return st;
}

/* Free v and fail with "WHAT expects KIND, got <v's type>". */
static mg_status type_fail(stp *s, mx_value *v, const char *what, const char *kind)
{
    char t[48];
    mx_value_type(v, t, sizeof t);
    mx_value_free(v);
    return mx_fail(&s->p, v->line, v->col, "%s expects %s, got %s", what, kind, t);
}

static mg_status eval_num(stp *s, const char *what, double *out, st_pos *at)
{
    mx_value v;
    mg_status st = eval_at(s, &v, at);
    if (st != MG_OK)
        return st;
    if (v.k != MX_NUM)
        return type_fail(s, &v, what, "a number");
    *out = v.v[0];
    return MG_OK;
}

static mg_status eval_vec3(stp *s, const char *what, mg_vec3 *out, st_pos *at)
{
    mx_value v;
    mg_status st = eval_at(s, &v, at);
    if (st != MG_OK)
        return st;
    if (v.k != MX_VEC || v.n != 3)
        return type_fail(s, &v, what, "a 3-vector [x, y, z]");
    out->x = v.v[0];
    out->y = v.v[1];
    out->z = v.v[2];
    return MG_OK;
}

static mg_vec3 v3scale(mg_vec3 a, double k)
{
    mg_vec3 r = {a.x * k, a.y * k, a.z * k};
    return r;
}

static bool v3finite(mg_vec3 a)
{
    return isfinite(a.x) && isfinite(a.y) && isfinite(a.z);
}

/* Unit direction; fails if zero. Scaled by its largest component first so that tiny or
 * huge (finite) inputs normalise without underflow or overflow. */
static mg_status unit_dir(stp *s, mg_vec3 d, const char *what, st_pos at, mg_vec3 *out)
{
    if (!v3finite(d))
        return mx_fail(&s->p, at.line, at.col, "%s has NaN", what);
    double m = fmax(fabs(d.x), fmax(fabs(d.y), fabs(d.z)));
    if (m == 0.0)
        return mx_fail(&s->p, at.line, at.col, "%s is zero", what);
    d = v3scale(d, 1.0 / m);
    double l = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    *out = v3scale(d, 1.0 / l);
    return MG_OK;
}

static mg_status chk_finite(stp *s, st_pos at, const double *v, size_t n);

static mg_status frame_at(stp *s, mg_vec3 origin, mg_vec3 normal, st_pos at, mg_frame *f)
{
    mg_vec3 n = {0, 0, 0};
    mg_status st = unit_dir(s, normal, "normal", at, &n);
    if (st != MG_OK)
        return st;
    double ov[3] = {origin.x, origin.y, origin.z};
    if ((st = chk_finite(s, at, ov, 3)) != MG_OK)
        return st;
    mg_error e;
    mg_error_clear(&e);
    if (mg_frame_from_normal(origin, n, f, &e) != MG_OK)
        return mx_fail(&s->p, at.line, at.col, "%s", e.msg);
    mg_vec3 *vs[4] = {&f->origin, &f->u, &f->v, &f->n};
    for (int i = 0; i < 4; i++) { /* no -0 in the model */
        if (vs[i]->x == 0.0)
            vs[i]->x = 0.0;
        if (vs[i]->y == 0.0)
            vs[i]->y = 0.0;
        if (vs[i]->z == 0.0)
            vs[i]->z = 0.0;
    }
    return MG_OK;
}

/* Lengths in mm must be finite and within +-MG_MAX_LENGTH, so that the writer can always
 * express them in a form the reader accepts again. */
static mg_status chk_finite(stp *s, st_pos at, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(v[i]))
            return mx_fail(&s->p, at.line, at.col,
                           "a length overflows on conversion to mm (it is not finite)");
        if (!(fabs(v[i]) <= MG_MAX_LENGTH))
            return mx_fail(&s->p, at.line, at.col, "a length of %g mm exceeds the limit of +-%.0f mm",
                           v[i], MG_MAX_LENGTH);
    }
    return MG_OK;
}

/* Scale a profile from file units to mm. */
static mg_status to_mm(stp *s, mg_csg *c, st_pos at)
{
    if (s->unit == 1.0)
        return MG_OK;
    double A[2][2] = {{s->unit, 0}, {0, s->unit}};
    mg_vec2 t = {0, 0};
    mg_error e;
    mg_error_clear(&e);
    if (mg_csg_transform(c, A, t, &e) != MG_OK)
        return mx_fail(&s->p, at.line, at.col, "%s", e.msg);
    if (!mx_csg_finite(c))
        return mx_fail(&s->p, at.line, at.col,
                       "a length converted to mm exceeds the limit of +-%.0f mm", MG_MAX_LENGTH);
    return MG_OK;
}

static mg_status eval_shape(stp *s, const char *what, mg_csg **out, st_pos *at)
{
    mx_value v;
    mg_status st = eval_at(s, &v, at);
    if (st != MG_OK)
        return st;
    if (v.k != MX_SHAPE)
        return type_fail(s, &v, what, "a shape");
    *out = v.shape;
    return MG_OK;
}

/* ---- names ---- */

static mg_status check_new_name(stp *s, const mg_token *t, const char *kind)
{
    char q[64];
    mx_quote(q, sizeof q, t->start, t->len);
    if (t->len == 2 && memcmp(t->start, "pi", 2) == 0)
        return mx_fail(&s->p, t->line, t->col, "cannot declare %s %s: it is a built-in constant",
                       kind, q);
    size_t idx = 0;
    if (mx_map_get(&s->p.symmap, t->start, t->len, &idx))
        return mx_fail(&s->p, t->line, t->col, "duplicate name %s (first declared at %d:%d)", q,
                       s->p.syms[idx].line, s->p.syms[idx].col);
    return MG_OK;
}

static mg_status add_sym(stp *s, const mg_token *t, bool is_param, mx_value *v, size_t *idx)
{
    mx_parser *p = &s->p;
    if (p->nsyms == p->capsyms) {
        size_t nc = p->capsyms ? p->capsyms * 2 : 16;
        mx_sym *ns = realloc(p->syms, nc * sizeof *ns);
        if (!ns)
            return nomem(s);
        p->syms = ns;
        p->capsyms = nc;
    }
    mx_sym *y = &p->syms[p->nsyms];
    y->name = dup_tok(t);
    if (!y->name || mx_map_put(&p->symmap, t->start, t->len, p->nsyms) != MG_OK) {
        free(y->name);
        return nomem(s);
    }
    y->val = *v;
    y->is_param = is_param;
    y->line = t->line;
    y->col = t->col;
    *idx = p->nsyms++;
    memset(v, 0, sizeof *v);
    return MG_OK;
}

/* Evaluate an override's text as an expression in the current environment. */
static mg_status eval_override(stp *s, const mg_override *o, mx_value *out)
{
    mx_parser *p = &s->p;
    mg_lexer saved_lx = p->lx;
    mg_token saved_cur = p->cur, saved_nxt = p->nxt;
    bool saved_has = p->has_nxt;
    bool saved_has_lexerr = p->has_lexerr;
    mg_error saved_lexerr = p->lexerr;
    const char *saved_file = p->file;
    p->has_lexerr = false;
    char fname[96];
    snprintf(fname, sizeof fname, "--set %.80s", o->name);
    p->file = fname;
    mx_lex_init(&p->lx, o->value, o->value ? strlen(o->value) : 0, fname);
    p->has_nxt = false;
    mg_status st = mx_advance(p);
    if (st == MG_OK && p->cur.kind == MG_TK_EOF)
        st = mx_fail(p, 1, 1, "empty value");
    if (st == MG_OK)
        st = mx_expr(p, out);
    if (st == MG_OK && p->cur.kind != MG_TK_EOF) {
        char d[80];
        mx_tok_describe(&p->cur, d, sizeof d);
        st = mx_fail(p, p->cur.line, p->cur.col, "unexpected %s after the value", d);
        mx_value_free(out);
    }
    p->lx = saved_lx;
    p->cur = saved_cur;
    p->nxt = saved_nxt;
    p->has_nxt = saved_has;
    p->has_lexerr = saved_has_lexerr;
    p->lexerr = saved_lexerr;
    p->file = saved_file;
    return st;
}

static bool same_type(const mx_value *a, const mx_value *b)
{
    return a->k == b->k && (a->k != MX_VEC || a->n == b->n);
}

static mg_status st_param_let(stp *s, bool is_param)
{
    mx_parser *p = &s->p;
    const char *kw = is_param ? "param" : "let";
    mg_status st = mx_advance(p);
    if (st != MG_OK)
        return st;
    if (p->cur.kind != MG_TK_IDENT) {
        char e[48];
        snprintf(e, sizeof e, "a name after '%s'", kw);
        return found_err(s, e);
    }
    mg_token name = p->cur;
    if ((st = check_new_name(s, &name, kw)) != MG_OK || (st = mx_advance(p)) != MG_OK)
        return st;
    if ((st = mx_expect(p, MG_TK_ASSIGN, "'='")) != MG_OK)
        return st;
    mx_value v;
    if ((st = mx_expr(p, &v)) != MG_OK)
        return st;
    if (is_param && v.k != MX_NUM && v.k != MX_VEC) {
        char t[48];
        mx_value_type(&v, t, sizeof t);
        mx_value_free(&v);
        return mx_fail(p, v.line, v.col,
                       "param '%.*s' must be a number or a vector, got %s (use 'let' for other "
                       "values)",
                       (int)(name.len > 40 ? 40 : name.len), name.start, t);
    }
    size_t idx = 0;
    if ((st = add_sym(s, &name, is_param, &v, &idx)) != MG_OK) {
        mx_value_free(&v);
        return st;
    }
    if (!is_param)
        return MG_OK;
    bool overridden = false;
    for (size_t i = 0; i < s->nov; i++) {
        const mg_override *o = &s->ov[i];
        if (strlen(o->name) != name.len || memcmp(o->name, name.start, name.len) != 0)
            continue;
        s->ov_used[i] = true;
        mx_value nv;
        if ((st = eval_override(s, o, &nv)) != MG_OK)
            return st;
        if (!same_type(&nv, &p->syms[idx].val)) {
            char t0[48], t1[48];
            mx_value_type(&p->syms[idx].val, t0, sizeof t0);
            mx_value_type(&nv, t1, sizeof t1);
            mx_value_free(&nv);
            char fname[96];
            snprintf(fname, sizeof fname, "--set %.80s", o->name);
            return mg_fail(p->err, MG_ERR_INPUT, fname, 1, 1,
                           "param '%s' is %s in the file, the override gives %s", o->name, t0, t1);
        }
        mx_value_free(&p->syms[idx].val);
        p->syms[idx].val = nv;
        overridden = true;
    }
    mg_joint *j = s->j;
    if (j->nparams == s->capparams) {
        size_t nc = s->capparams ? s->capparams * 2 : 8;
        mg_param *np = realloc(j->params, nc * sizeof *np);
        if (!np)
            return nomem(s);
        j->params = np;
        s->capparams = nc;
    }
    mg_param *pr = &j->params[j->nparams];
    pr->name = mg_strdup(p->syms[idx].name);
    if (!pr->name)
        return nomem(s);
    pr->value = p->syms[idx].val.k == MX_NUM ? p->syms[idx].val.v[0] : NAN;
    pr->overridden = overridden;
    j->nparams++;
    return MG_OK;
}

/* ---- units, tool, joint ---- */

static mg_status st_units(stp *s)
{
    mx_parser *p = &s->p;
    mg_token kw = p->cur;
    if (s->units_at.line)
        return mx_fail(p, kw.line, kw.col, "duplicate 'units' (first at %d:%d)", s->units_at.line,
                       s->units_at.col);
    if (s->geometry_seen)
        return mx_fail(p, kw.line, kw.col,
                       "'units' must come before any 'tool', 'part' or 'assembly' statement");
    s->units_at.line = kw.line;
    s->units_at.col = kw.col;
    mg_status st = mx_advance(p);
    if (st != MG_OK)
        return st;
    if (mx_is_ident(&p->cur, "mm")) {
        s->unit = 1.0;
    } else if (mx_is_ident(&p->cur, "in")) {
        s->unit = MM_PER_IN;
        s->j->units_inch = true;
    } else if (p->cur.kind == MG_TK_IDENT) {
        char q[64];
        mx_quote(q, sizeof q, p->cur.start, p->cur.len);
        return mx_fail(p, p->cur.line, p->cur.col, "unknown unit %s (expected 'mm' or 'in')", q);
    } else {
        return found_err(s, "'mm' or 'in'");
    }
    return mx_advance(p);
}

static mg_status st_tool(stp *s)
{
    mx_parser *p = &s->p;
    mg_token kw = p->cur;
    if (s->tool_at.line)
        return mx_fail(p, kw.line, kw.col, "duplicate 'tool radius' (first at %d:%d)",
                       s->tool_at.line, s->tool_at.col);
    s->tool_at.line = kw.line;
    s->tool_at.col = kw.col;
    s->geometry_seen = true;
    mg_status st = mx_advance(p);
    if (st == MG_OK)
        st = expect_word(s, "radius");
    double r = 0;
    st_pos at = {0, 0};
    if (st == MG_OK)
        st = eval_num(s, "tool radius", &r, &at);
    if (st != MG_OK)
        return st;
    if (r < 0)
        return mx_fail(p, at.line, at.col, "tool radius is negative (%g); it must be >= 0", r);
    s->j->tool_radius = r * s->unit;
    st = chk_finite(s, at, &s->j->tool_radius, 1);
    if (st == MG_OK && s->j->tool_radius > MG_MAX_RADIUS)
        return mx_fail(p, at.line, at.col, "tool radius %g mm exceeds the limit of %g mm",
                       s->j->tool_radius, MG_MAX_RADIUS);
    s->j->bits[0] = s->j->tool_radius;
    s->j->nbits = 1;
    /* `tool radius R, R2, ...`: the other bits of the joint (docs/mxg-language.md) */
    while (st == MG_OK && p->cur.kind == MG_TK_COMMA) {
        if (s->j->nbits >= MG_MAX_BITS)
            return mx_fail(p, p->cur.line, p->cur.col, "at most %d bits after 'tool radius'", MG_MAX_BITS);
        st = mx_advance(p);
        double b = 0;
        if (st == MG_OK)
            st = eval_num(s, "bit radius", &b, &at);
        if (st == MG_OK && !(b > 0))
            return mx_fail(p, at.line, at.col, "bit radius must be positive (got %g)", b);
        if (st == MG_OK && b * s->unit > MG_MAX_RADIUS)
            return mx_fail(p, at.line, at.col, "bit radius %g mm exceeds the limit of %g mm", b * s->unit,
                           MG_MAX_RADIUS);
        if (st == MG_OK) {
            s->j->bits[s->j->nbits] = b * s->unit;
            st = chk_finite(s, at, &s->j->bits[s->j->nbits], 1);
            s->j->nbits++;
        }
    }
    return st;
}

static mg_status read_string(stp *s, char **out)
{
    if (s->p.cur.kind != MG_TK_STRING)
        return found_err(s, "a string");
    mg_status st = mx_lex_string_value(&s->p.lx, &s->p.cur, out, s->p.err);
    if (st != MG_OK)
        return st;
    return mx_advance(&s->p);
}

static mg_status st_joint(stp *s)
{
    mx_parser *p = &s->p;
    mg_token kw = p->cur;
    if (s->joint_at.line)
        return mx_fail(p, kw.line, kw.col, "duplicate 'joint' block (first at %d:%d)",
                       s->joint_at.line, s->joint_at.col);
    s->joint_at.line = kw.line;
    s->joint_at.col = kw.col;
    mg_status st = mx_advance(p);
    if (st == MG_OK)
        st = read_string(s, &s->j->meta.name);
    if (st == MG_OK)
        st = mx_expect(p, MG_TK_LBRACE, "'{'");
    static const char *const fields[] = {"japanese", "family", "source", "description"};
    st_pos seen[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
    while (st == MG_OK) {
        if ((st = skip_semis(s)) != MG_OK)
            break;
        if (p->cur.kind == MG_TK_RBRACE)
            return mx_advance(p);
        if (p->cur.kind != MG_TK_IDENT) {
            if (p->cur.kind == MG_TK_EOF)
                return mx_fail(p, p->cur.line, p->cur.col,
                               "unexpected end of file: the joint block opened at %d:%d is not closed",
                               kw.line, kw.col);
            return found_err(s, "a joint field (japanese, family, source, description) or '}'");
        }
        int f = -1;
        for (int i = 0; i < 4; i++)
            if (mx_is_ident(&p->cur, fields[i]))
                f = i;
        if (f < 0) {
            return unknown_word(s, "joint field", "", fields, 4, "japanese, family, source or description");
        }
        if (seen[f].line)
            return mx_fail(p, p->cur.line, p->cur.col, "duplicate '%s' (first at %d:%d)",
                           fields[f], seen[f].line, seen[f].col);
        seen[f].line = p->cur.line;
        seen[f].col = p->cur.col;
        if ((st = mx_advance(p)) != MG_OK)
            break;
        if (f == 1) {
            static const char *const fams[] = {"splice", "corner", "cross", "other"};
            bool ok = false;
            for (int i = 0; i < 4; i++)
                ok |= mx_is_ident(&p->cur, fams[i]);
            if (!ok) {
                if (p->cur.kind != MG_TK_IDENT)
                    return found_err(s, "a family (splice, corner, cross or other)");
                char q[64];
                mx_quote(q, sizeof q, p->cur.start, p->cur.len);
                return mx_fail(p, p->cur.line, p->cur.col,
                               "unknown family %s (expected splice, corner, cross or other)", q);
            }
            s->j->meta.family = dup_tok(&p->cur);
            if (!s->j->meta.family)
                return nomem(s);
            st = mx_advance(p);
        } else {
            char **dst = f == 0 ? &s->j->meta.japanese
                         : f == 2 ? &s->j->meta.source : &s->j->meta.description;
            st = read_string(s, dst);
        }
    }
    return st;
}

/* ---- parts ---- */

static mg_status eval_stock(stp *s, mg_part *part)
{
    mx_parser *p = &s->p;
    static const char *const kinds[] = {"box", "cylinder", "extrude"};
    if (p->cur.kind != MG_TK_IDENT)
        return found_err(s, "a stock kind (box, cylinder or extrude)");
    int kind = -1;
    for (int i = 0; i < 3; i++)
        if (mx_is_ident(&p->cur, kinds[i]))
            kind = i;
    if (kind < 0) {
        return unknown_word(s, "stock kind", "", kinds, 3, "box, cylinder or extrude");
    }
    mx_args a;
    memset(&a, 0, sizeof a);
    snprintf(a.fname, sizeof a.fname, "%s", kinds[kind]);
    a.line = p->cur.line;
    a.col = p->cur.col;
    mg_status st = mx_advance(p);
    if (st == MG_OK && p->cur.kind != MG_TK_LPAREN)
        st = found_err(s, "'('");
    if (st == MG_OK)
        st = mx_parse_args(p, &a);
    if (st != MG_OK) {
        mx_args_free(&a);
        return st;
    }
    mg_stock *sk = &part->stock;
    mx_value *sl[4];
    double u = s->unit;
    if (kind == 0) {
        static const char *const names[] = {"min", "max"};
        double mn[3], mx[3];
        st = mx_bind(p, &a, names, 2, 2, sl);
        for (int i = 0; i < 2 && st == MG_OK; i++)
            if (!sl[i])
                st = mx_fail(p, a.line, a.col, "box() is missing argument '%s'", names[i]);
        if (st == MG_OK)
            st = mx_want_vec(p, &a, "min", sl[0], 3, mn);
        if (st == MG_OK)
            st = mx_want_vec(p, &a, "max", sl[1], 3, mx);
        if (st == MG_OK && !(mx[0] > mn[0] && mx[1] > mn[1] && mx[2] > mn[2]))
            st = mx_fail(p, sl[1]->line, sl[1]->col,
                         "box() needs max > min in x, y and z, got min [%g, %g, %g] and max "
                         "[%g, %g, %g]",
                         mn[0], mn[1], mn[2], mx[0], mx[1], mx[2]);
        if (st == MG_OK) {
            sk->kind = MG_STOCK_BOX;
            sk->min = (mg_vec3){mn[0] * u, mn[1] * u, mn[2] * u};
            sk->max = (mg_vec3){mx[0] * u, mx[1] * u, mx[2] * u};
        }
    } else if (kind == 1) {
        static const char *const names[] = {"base", "axis", "radius", "length"};
        double base[3], axis[3] = {0, 0, 1}, r = 0, len = 0;
        st = mx_bind(p, &a, names, 4, 4, sl);
        for (int i = 0; i < 4 && st == MG_OK; i++)
            if (!sl[i] && i != 1)
                st = mx_fail(p, a.line, a.col, "cylinder() is missing argument '%s'", names[i]);
        if (st == MG_OK)
            st = mx_want_vec(p, &a, "base", sl[0], 3, base);
        if (st == MG_OK && sl[1])
            st = mx_want_vec(p, &a, "axis", sl[1], 3, axis);
        if (st == MG_OK)
            st = mx_want_num(p, &a, "radius", sl[2], &r);
        if (st == MG_OK)
            st = mx_want_num(p, &a, "length", sl[3], &len);
        if (st == MG_OK && !(r > 0))
            st = mx_fail(p, sl[2]->line, sl[2]->col, "cylinder() radius must be positive, got %g", r);
        if (st == MG_OK && !(len > 0))
            st = mx_fail(p, sl[3]->line, sl[3]->col, "cylinder() length must be positive, got %g",
                         len);
        mg_vec3 ax = {axis[0], axis[1], axis[2]};
        st_pos ap = sl[1] ? (st_pos){sl[1]->line, sl[1]->col} : (st_pos){a.line, a.col};
        if (st == MG_OK)
            st = unit_dir(s, ax, "axis", ap, &ax);
        if (st == MG_OK) {
            sk->kind = MG_STOCK_CYLINDER;
            sk->base = (mg_vec3){base[0] * u, base[1] * u, base[2] * u};
            sk->axis = ax;
            sk->radius = r * u;
            sk->length = len * u;
            st = frame_at(s, sk->base, ax, ap, &sk->frame);
        }
    } else {
        static const char *const names[] = {"origin", "normal", "height", "profile"};
        double o[3], n[3], h = 0;
        st = mx_bind(p, &a, names, 4, 4, sl);
        for (int i = 0; i < 4 && st == MG_OK; i++)
            if (!sl[i])
                st = mx_fail(p, a.line, a.col, "extrude() is missing argument '%s'", names[i]);
        if (st == MG_OK)
            st = mx_want_vec(p, &a, "origin", sl[0], 3, o);
        if (st == MG_OK)
            st = mx_want_vec(p, &a, "normal", sl[1], 3, n);
        if (st == MG_OK)
            st = mx_want_num(p, &a, "height", sl[2], &h);
        if (st == MG_OK && !(h > 0))
            st = mx_fail(p, sl[2]->line, sl[2]->col, "extrude() height must be positive, got %g", h);
        mg_csg *prof = NULL;
        if (st == MG_OK)
            st = mx_want_shape(p, &a, "profile", sl[3], &prof);
        if (st == MG_OK)
            st = mx_normalize(p, &prof, sl[3]->line, sl[3]->col);
        if (st == MG_OK) {
            st_pos np = {sl[1]->line, sl[1]->col};
            mg_vec3 org = {o[0] * u, o[1] * u, o[2] * u};
            sk->kind = MG_STOCK_EXTRUDE;
            sk->height = h * u;
            sk->profile = prof;
            st = frame_at(s, org, (mg_vec3){n[0], n[1], n[2]}, np, &sk->frame);
            if (st == MG_OK)
                st = to_mm(s, prof, (st_pos){sl[3]->line, sl[3]->col});
        }
    }
    mx_args_free(&a);
    if (st == MG_OK) {
        double v[] = {sk->min.x, sk->min.y, sk->min.z, sk->max.x, sk->max.y, sk->max.z,
                      sk->base.x, sk->base.y, sk->base.z, sk->radius, sk->length, sk->height};
        st = chk_finite(s, (st_pos){a.line, a.col}, v, sizeof v / sizeof v[0]);
    }
    return st;
}

static mg_status parse_cut(stp *s, mg_part *part, mx_map *cutnames, size_t *capcuts)
{
    mx_parser *p = &s->p;
    mg_status st = mx_advance(p); /* 'cut' */
    if (st != MG_OK)
        return st;
    if (p->cur.kind != MG_TK_IDENT)
        return found_err(s, "a cut name after 'cut'");
    mg_token name = p->cur;
    size_t idx = 0;
    if (mx_map_get(cutnames, name.start, name.len, &idx)) {
        char q[64];
        mx_quote(q, sizeof q, name.start, name.len);
        return mx_fail(p, name.line, name.col, "duplicate cut name %s (first declared at %d:%d)", q,
                       part->cuts[idx].line, part->cuts[idx].col);
    }
    if (part->ncuts == *capcuts) {
        size_t cap = *capcuts ? *capcuts * 2 : 4;
        mg_cut *nc = realloc(part->cuts, cap * sizeof *nc);
        if (!nc)
            return nomem(s);
        part->cuts = nc;
        *capcuts = cap;
    }
    mg_cut *c = &part->cuts[part->ncuts];
    memset(c, 0, sizeof *c);
    c->name = dup_tok(&name);
    c->line = name.line;
    c->col = name.col;
    c->radius = NAN;
    if (!c->name)
        return nomem(s);
    part->ncuts++;
    if (mx_map_put(cutnames, name.start, name.len, part->ncuts - 1) != MG_OK)
        return nomem(s);
    char cq[64];
    mx_quote(cq, sizeof cq, name.start, name.len);
    if ((st = mx_advance(p)) != MG_OK || (st = mx_expect(p, MG_TK_LBRACE, "'{'")) != MG_OK)
        return st;
    static const char *const items[] = {"plane", "depth", "radius", "profile"};
    st_pos seen[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
    mg_vec3 origin = {0, 0, 0}, normal = {0, 0, 1};
    st_pos npos = {0, 0};
    while (st == MG_OK) {
        if ((st = skip_semis(s)) != MG_OK)
            break;
        if (p->cur.kind == MG_TK_RBRACE) {
            for (int i = 0; i < 4; i++)
                if (!seen[i].line && i != 2)
                    return mx_fail(p, name.line, name.col, "cut %s has no %s", cq, items[i]);
            st = frame_at(s, v3scale(origin, s->unit), normal, npos, &c->frame);
            if (st == MG_OK)
                st = mx_advance(p);
            return st;
        }
        if (p->cur.kind == MG_TK_EOF)
            return mx_fail(p, p->cur.line, p->cur.col,
                           "unexpected end of file: cut %s (at %d:%d) is not closed with '}'", cq,
                           name.line, name.col);
        if (p->cur.kind != MG_TK_IDENT)
            return found_err(s, "plane, depth, radius, profile or '}'");
        int f = -1;
        for (int i = 0; i < 4; i++)
            if (mx_is_ident(&p->cur, items[i]))
                f = i;
        if (f < 0) {
            return unknown_word(s, "statement", " in a cut", items, 4, "plane, depth, radius or profile");
        }
        if (seen[f].line)
            return mx_fail(p, p->cur.line, p->cur.col, "duplicate '%s' in cut %s (first at %d:%d)",
                           items[f], cq, seen[f].line, seen[f].col);
        seen[f].line = p->cur.line;
        seen[f].col = p->cur.col;
        if ((st = mx_advance(p)) != MG_OK)
            break;
        st_pos at = {0, 0};
        if (f == 0) {
            if ((st = expect_word(s, "origin")) != MG_OK ||
                (st = eval_vec3(s, "plane origin", &origin, &at)) != MG_OK ||
                (st = expect_word(s, "normal")) != MG_OK ||
                (st = eval_vec3(s, "plane normal", &normal, &npos)) != MG_OK)
                return st;
            mg_vec3 dummy = {0, 0, 0};
            if ((st = unit_dir(s, normal, "normal", npos, &dummy)) != MG_OK)
                return st;
        } else if (f == 1) {
            double d = 0;
            if ((st = eval_num(s, "depth", &d, &at)) != MG_OK)
                return st;
            if (d < 0)
                return mx_fail(p, at.line, at.col, "depth is negative (%g); it must be >= 0", d);
            c->depth = d * s->unit;
            if ((st = chk_finite(s, at, &c->depth, 1)) != MG_OK)
                return st;
        } else if (f == 2) {
            double r = 0;
            if ((st = eval_num(s, "radius", &r, &at)) != MG_OK)
                return st;
            if (r < 0)
                return mx_fail(p, at.line, at.col, "radius is negative (%g); it must be >= 0", r);
            c->radius = r * s->unit;
            if ((st = chk_finite(s, at, &c->radius, 1)) != MG_OK)
                return st;
            if (c->radius > MG_MAX_RADIUS)
                return mx_fail(p, at.line, at.col, "radius %g mm exceeds the limit of %g mm", c->radius,
                               MG_MAX_RADIUS);
        } else {
            mg_csg *prof = NULL;
            if ((st = eval_shape(s, "profile", &prof, &at)) != MG_OK)
                return st;
            if ((st = mx_normalize(p, &prof, at.line, at.col)) != MG_OK)
                return st;
            c->profile = prof;
            if ((st = to_mm(s, prof, at)) != MG_OK)
                return st;
        }
    }
    return st;
}

/* Double (from 4) the capacity *cap of an array of items of `size` bytes and of its
 * source positions; false when out of memory (what was reallocated stays valid). */
static bool grow_with_pos(void **items, size_t size, st_pos **at, size_t *cap)
{
    size_t nc = *cap ? *cap * 2 : 4;
    void *ni = realloc(*items, nc * size);
    if (!ni)
        return false;
    *items = ni;
    st_pos *na = realloc(*at, nc * sizeof *na);
    if (!na)
        return false;
    *at = na;
    *cap = nc;
    return true;
}

/* `allow end_grain` (cur is `allow`): the only permission so far; *at is where it was
 * given before in the same scope (line 0: not yet), `scope` names it for the duplicate
 * message ("" at the top level, " in part 'p'" in a part). */
static mg_status st_allow(stp *s, st_pos *at, const char *scope)
{
    mx_parser *p = &s->p;
    st_pos kw = {p->cur.line, p->cur.col};
    mg_status st = mx_advance(p);
    if (st != MG_OK)
        return st;
    if (p->cur.kind != MG_TK_IDENT)
        return found_err(s, "a permission after 'allow' ('end_grain')");
    if (!mx_is_ident(&p->cur, "end_grain")) {
        static const char *const words[] = {"end_grain"};
        return unknown_word(s, "permission", " after 'allow'", words, 1, "'end_grain'");
    }
    if (at->line)
        return mx_fail(p, kw.line, kw.col, "duplicate 'allow end_grain'%s (first at %d:%d)", scope, at->line,
                       at->col);
    *at = kw;
    return mx_advance(p);
}

static mg_status st_part(stp *s)
{
    mx_parser *p = &s->p;
    s->geometry_seen = true;
    mg_status st = mx_advance(p);
    if (st != MG_OK)
        return st;
    if (p->cur.kind != MG_TK_IDENT)
        return found_err(s, "a part name after 'part'");
    mg_token name = p->cur;
    char q[64];
    mx_quote(q, sizeof q, name.start, name.len);
    size_t idx = 0;
    if (mx_map_get(&s->parts, name.start, name.len, &idx))
        return mx_fail(p, name.line, name.col, "duplicate part name %s (first declared at %d:%d)",
                       q, s->part_at[idx].line, s->part_at[idx].col);
    mg_joint *j = s->j;
    if (j->nparts == s->capparts) {
        void *items = j->parts;
        bool ok = grow_with_pos(&items, sizeof *j->parts, &s->part_at, &s->capparts);
        j->parts = items;
        if (!ok)
            return nomem(s);
    }
    mg_part *part = &j->parts[j->nparts];
    memset(part, 0, sizeof *part);
    part->name = dup_tok(&name);
    part->line = name.line;
    part->col = name.col;
    if (!part->name)
        return nomem(s);
    s->part_at[j->nparts] = (st_pos){name.line, name.col};
    j->nparts++;
    if (mx_map_put(&s->parts, name.start, name.len, j->nparts - 1) != MG_OK)
        return nomem(s);
    if ((st = mx_advance(p)) != MG_OK || (st = mx_expect(p, MG_TK_LBRACE, "'{'")) != MG_OK)
        return st;
    mx_map cutnames;
    memset(&cutnames, 0, sizeof cutnames);
    st_pos stock_at = {0, 0}, allow_at = {0, 0};
    size_t capcuts = 0;
    while (st == MG_OK) {
        if ((st = skip_semis(s)) != MG_OK)
            break;
        if (p->cur.kind == MG_TK_RBRACE) {
            if (!stock_at.line) {
                st = mx_fail(p, name.line, name.col, "part %s has no stock", q);
                break;
            }
            st = mx_advance(p);
            break;
        }
        if (mx_is_ident(&p->cur, "stock")) {
            if (stock_at.line) {
                st = mx_fail(p, p->cur.line, p->cur.col,
                             "part %s has a second stock (first at %d:%d)", q, stock_at.line,
                             stock_at.col);
                break;
            }
            stock_at = (st_pos){p->cur.line, p->cur.col};
            if ((st = mx_advance(p)) == MG_OK)
                st = eval_stock(s, part);
        } else if (mx_is_ident(&p->cur, "cut")) {
            st = parse_cut(s, part, &cutnames, &capcuts);
        } else if (mx_is_ident(&p->cur, "allow")) {
            char scope[96];
            snprintf(scope, sizeof scope, " in part %s", q);
            st = st_allow(s, &allow_at, scope);
            if (st == MG_OK)
                part->allow_end_grain = true;
        } else if (p->cur.kind == MG_TK_EOF) {
            st = mx_fail(p, p->cur.line, p->cur.col,
                         "unexpected end of file: part %s (at %d:%d) is not closed with '}'", q,
                         name.line, name.col);
        } else if (p->cur.kind == MG_TK_IDENT) {
            static const char *const words[] = {"stock", "cut", "allow"};
            st = unknown_word(s, "statement", " in a part", words, 3, "'stock', 'cut', 'allow' or '}'");
        } else {
            st = found_err(s, "'stock', 'cut', 'allow' or '}'");
        }
    }
    mx_map_free(&cutnames);
    return st;
}

/* ---- assembly ---- */

static mg_status find_part(stp *s, size_t *idx)
{
    mx_parser *p = &s->p;
    if (p->cur.kind != MG_TK_IDENT)
        return found_err(s, "a part name");
    if (mx_map_get(&s->parts, p->cur.start, p->cur.len, idx))
        return mx_advance(p);
    char q[64];
    mx_quote(q, sizeof q, p->cur.start, p->cur.len);
    const char *sug = NULL;
    const char **names = NULL;
    if (s->j->nparts <= 20000 && p->cur.len <= 64)
        names = malloc(s->j->nparts * sizeof *names + 1);
    if (names) {
        for (size_t i = 0; i < s->j->nparts; i++)
            names[i] = s->j->parts[i].name;
        sug = mx_suggest(p->cur.start, p->cur.len, names, s->j->nparts);
    }
    mg_status st;
    if (sug)
        st = mx_fail(p, p->cur.line, p->cur.col, "unknown part %s (did you mean '%s'?)", q, sug);
    else
        st = mx_fail(p, p->cur.line, p->cur.col, "unknown part %s", q);
    free(names);
    return st;
}

/* Rotation by deg about unit axis k (Rodrigues), exact at the special angles. */
static void axis_rot(mg_vec3 k, double deg, double R[3][3])
{
    double c = mx_cos_deg(deg), sn = mx_sin_deg(deg), t = 1 - c;
    R[0][0] = c + k.x * k.x * t;
    R[0][1] = k.x * k.y * t - k.z * sn;
    R[0][2] = k.x * k.z * t + k.y * sn;
    R[1][0] = k.y * k.x * t + k.z * sn;
    R[1][1] = c + k.y * k.y * t;
    R[1][2] = k.y * k.z * t - k.x * sn;
    R[2][0] = k.z * k.x * t - k.y * sn;
    R[2][1] = k.z * k.y * t + k.x * sn;
    R[2][2] = c + k.z * k.z * t;
}

static void clean_xform(mg_xform *x)
{
    double *d[12];
    int k = 0;
    for (int i = 0; i < 3; i++)
        for (int m = 0; m < 3; m++)
            d[k++] = &x->rot[i][m];
    d[k++] = &x->t.x;
    d[k++] = &x->t.y;
    d[k++] = &x->t.z;
    for (int i = 0; i < k; i++)
        if (*d[i] == 0.0)
            *d[i] = 0.0;
}

static mg_status parse_state(stp *s, mx_map *keys)
{
    mx_parser *p = &s->p;
    mg_status st = mx_advance(p); /* 'state' */
    double key = 0;
    st_pos at = {0, 0};
    if (st == MG_OK)
        st = eval_num(s, "state", &key, &at);
    if (st != MG_OK)
        return st;
    if (!(key > 0))
        return mx_fail(p, at.line, at.col,
                       "state key must be > 0, got %g (state 0 is the assembled configuration)",
                       key);
    size_t idx = 0;
    if (mx_map_get(keys, (const char *)&key, sizeof key, &idx))
        return mx_fail(p, at.line, at.col, "duplicate state %g (first declared at %d:%d)", key,
                       s->state_at[idx].line, s->state_at[idx].col);
    mg_joint *j = s->j;
    if (j->nstates == s->capstates) {
        void *items = j->states;
        bool ok = grow_with_pos(&items, sizeof *j->states, &s->state_at, &s->capstates);
        j->states = items;
        if (!ok)
            return nomem(s);
    }
    mg_state *S = &j->states[j->nstates];
    memset(S, 0, sizeof *S);
    S->key = key;
    s->state_at[j->nstates] = at;
    j->nstates++;
    if (mx_map_put(keys, (const char *)&key, sizeof key, j->nstates - 1) != MG_OK)
        return nomem(s);
    if ((st = mx_expect(p, MG_TK_LBRACE, "'{' after the state key")) != MG_OK)
        return st;
    mx_map moved;
    memset(&moved, 0, sizeof moved);
    size_t capmoves = 0;
    while (st == MG_OK) {
        if ((st = skip_semis(s)) != MG_OK)
            break;
        if (p->cur.kind == MG_TK_RBRACE) {
            st = mx_advance(p);
            break;
        }
        bool is_move = mx_is_ident(&p->cur, "move"), is_rot = mx_is_ident(&p->cur, "rotate");
        if (!is_move && !is_rot) {
            if (p->cur.kind == MG_TK_EOF)
                st = mx_fail(p, p->cur.line, p->cur.col,
                             "unexpected end of file: state %g (at %d:%d) is not closed with '}'",
                             key, at.line, at.col);
            else if (p->cur.kind == MG_TK_IDENT) {
                static const char *const words[] = {"move", "rotate"};
                st = unknown_word(s, "statement", " in a state", words, 2, "'move', 'rotate' or '}'");
            } else
                st = found_err(s, "'move', 'rotate' or '}'");
            break;
        }
        size_t part = 0;
        st_pos opat = {p->cur.line, p->cur.col};
        if ((st = mx_advance(p)) != MG_OK || (st = find_part(s, &part)) != MG_OK)
            break;
        mg_xform op = mg_xform_identity();
        if (is_move) {
            mg_vec3 d = {0, 0, 0};
            if ((st = expect_word(s, "by")) != MG_OK || (st = eval_vec3(s, "move ... by", &d, NULL)) != MG_OK)
                break;
            op.t = v3scale(d, s->unit);
        } else {
            mg_vec3 ax, pivot = {0, 0, 0};
            st_pos ap = {0, 0};
            double deg = 0;
            if ((st = expect_word(s, "about")) != MG_OK ||
                (st = eval_vec3(s, "rotate ... about", &ax, &ap)) != MG_OK ||
                (st = unit_dir(s, ax, "rotation axis", ap, &ax)) != MG_OK ||
                (st = expect_word(s, "by")) != MG_OK ||
                (st = eval_num(s, "rotate ... by", &deg, NULL)) != MG_OK)
                break;
            if (mx_is_ident(&p->cur, "at")) {
                if ((st = mx_advance(p)) != MG_OK ||
                    (st = eval_vec3(s, "rotate ... at", &pivot, NULL)) != MG_OK)
                    break;
            }
            pivot = v3scale(pivot, s->unit);
            axis_rot(ax, deg, op.rot);
            mg_vec3 rp = {op.rot[0][0] * pivot.x + op.rot[0][1] * pivot.y + op.rot[0][2] * pivot.z,
                          op.rot[1][0] * pivot.x + op.rot[1][1] * pivot.y + op.rot[1][2] * pivot.z,
                          op.rot[2][0] * pivot.x + op.rot[2][1] * pivot.y + op.rot[2][2] * pivot.z};
            op.t = (mg_vec3){pivot.x - rp.x, pivot.y - rp.y, pivot.z - rp.z};
        }
        size_t mi = 0;
        bool seen = mx_map_get(&moved, (const char *)&part, sizeof part, &mi);
        mg_xform x = seen ? mg_xform_compose(&op, &S->moves[mi].x) : op;
        clean_xform(&x);
        double tv[] = {x.t.x, x.t.y, x.t.z};
        if ((st = chk_finite(s, opat, tv, 3)) != MG_OK)
            break;
        if (seen) {
            S->moves[mi].x = x;
        } else {
            if (S->nmoves == capmoves) {
                size_t nc = capmoves ? capmoves * 2 : 4;
                mg_placement *nm = realloc(S->moves, nc * sizeof *nm);
                if (!nm) {
                    st = nomem(s);
                    break;
                }
                S->moves = nm;
                capmoves = nc;
            }
            S->moves[S->nmoves].part = part;
            S->moves[S->nmoves].x = x;
            if (mx_map_put(&moved, (const char *)&part, sizeof part, S->nmoves) != MG_OK) {
                st = nomem(s);
                break;
            }
            S->nmoves++;
        }
    }
    mx_map_free(&moved);
    return st;
}

static mg_status st_assembly(stp *s)
{
    mx_parser *p = &s->p;
    mg_token kw = p->cur;
    if (s->assembly_at.line)
        return mx_fail(p, kw.line, kw.col, "duplicate 'assembly' block (first at %d:%d)",
                       s->assembly_at.line, s->assembly_at.col);
    s->assembly_at = (st_pos){kw.line, kw.col};
    s->geometry_seen = true;
    mg_status st = mx_advance(p);
    if (st == MG_OK)
        st = mx_expect(p, MG_TK_LBRACE, "'{' after 'assembly'");
    mx_map keys;
    memset(&keys, 0, sizeof keys);
    while (st == MG_OK) {
        if ((st = skip_semis(s)) != MG_OK)
            break;
        if (p->cur.kind == MG_TK_RBRACE) {
            st = mx_advance(p);
            break;
        }
        if (mx_is_ident(&p->cur, "state")) {
            st = parse_state(s, &keys);
        } else if (p->cur.kind == MG_TK_EOF) {
            st = mx_fail(p, p->cur.line, p->cur.col,
                         "unexpected end of file: the assembly block (at %d:%d) is not closed "
                         "with '}'",
                         kw.line, kw.col);
        } else {
            st = found_err(s, "'state' or '}'");
        }
    }
    mx_map_free(&keys);
    return st;
}

/* ---- top level ---- */

static int cmp_state(const void *a, const void *b)
{
    double x = ((const mg_state *)a)->key, y = ((const mg_state *)b)->key;
    return x < y ? -1 : x > y;
}

static mg_status parse_file(stp *s)
{
    mx_parser *p = &s->p;
    mg_status st = mx_advance(p);
    while (st == MG_OK) {
        if ((st = skip_semis(s)) != MG_OK)
            break;
        if (p->cur.kind == MG_TK_EOF)
            break;
        if (p->cur.kind != MG_TK_IDENT) {
            st = found_err(s, "a statement (units, tool, param, let, joint, part, assembly or allow)");
            break;
        }
        if (mx_is_ident(&p->cur, "units"))
            st = st_units(s);
        else if (mx_is_ident(&p->cur, "tool"))
            st = st_tool(s);
        else if (mx_is_ident(&p->cur, "param"))
            st = st_param_let(s, true);
        else if (mx_is_ident(&p->cur, "let"))
            st = st_param_let(s, false);
        else if (mx_is_ident(&p->cur, "joint"))
            st = st_joint(s);
        else if (mx_is_ident(&p->cur, "part"))
            st = st_part(s);
        else if (mx_is_ident(&p->cur, "assembly"))
            st = st_assembly(s);
        else if (mx_is_ident(&p->cur, "allow"))
            st = st_allow(s, &s->allow_at, "");
        else {
            char q[64];
            mx_quote(q, sizeof q, p->cur.start, p->cur.len);
            if (mx_is_ident(&p->cur, "stock") || mx_is_ident(&p->cur, "cut"))
                st = mx_fail(p, p->cur.line, p->cur.col, "%s is only valid inside a part", q);
            else if (mx_is_ident(&p->cur, "state"))
                st = mx_fail(p, p->cur.line, p->cur.col, "%s is only valid inside assembly", q);
            else
                st = unknown_word(s, "statement", "", top_words, 8,
                                  "units, tool, param, let, joint, part, assembly or allow");
        }
    }
    if (st != MG_OK)
        return st;
    for (size_t i = 0; i < s->nov; i++) {
        if (s->ov_used[i])
            continue;
        const char *nm = s->ov[i].name;
        size_t idx = 0;
        if (mx_map_get(&p->symmap, nm, strlen(nm), &idx))
            return mg_fail(p->err, MG_ERR_INPUT, "--set", 0, 0,
                           "'%.80s' is a let, not a param (only params can be overridden)", nm);
        const char *sug = NULL;
        const char **names = malloc(s->j->nparams * sizeof *names + 1);
        if (names) {
            for (size_t k = 0; k < s->j->nparams; k++)
                names[k] = s->j->params[k].name;
            sug = mx_suggest(nm, strlen(nm), names, s->j->nparams);
        }
        if (sug)
            st = mg_fail(p->err, MG_ERR_INPUT, "--set", 0, 0,
                         "no param named '%.80s' (did you mean '%s'?)", nm, sug);
        else
            st = mg_fail(p->err, MG_ERR_INPUT, "--set", 0, 0, "no param named '%.80s'", nm);
        free(names);
        return st;
    }
    if (s->j->nparts == 0)
        return mx_fail(p, p->cur.line, p->cur.col, "the file declares no part");
    for (size_t i = 0; s->allow_at.line && i < s->j->nparts; i++)
        s->j->parts[i].allow_end_grain = true; /* top-level `allow end_grain`: every part */
    if (s->j->nstates > 1)
        qsort(s->j->states, s->j->nstates, sizeof *s->j->states, cmp_state);
    return MG_OK;
}

mg_status mg_mxg_parse(const char *text, size_t len, const char *filename,
                       const mg_override *ov, size_t nov, mg_joint **out, mg_error *err)
{
    mg_error local;
    mg_error_clear(&local);
    if (out)
        *out = NULL;
    if (!filename)
        filename = "<input>";
    if (!out)
        return mg_fail(err, MG_ERR_INTERNAL, filename, 0, 0, "mg_mxg_parse: out is NULL");
    for (size_t i = 0; i < nov; i++) {
        if (!ov[i].name || !ov[i].name[0] || !ov[i].value)
            return mg_fail(err, MG_ERR_INPUT, "--set", 0, 0, "malformed override (NAME=VALUE)");
        for (size_t k = 0; k < i; k++)
            if (strcmp(ov[i].name, ov[k].name) == 0)
                return mg_fail(err, MG_ERR_INPUT, "--set", 0, 0, "'%.80s' is set twice",
                               ov[i].name);
    }
    stp s;
    memset(&s, 0, sizeof s);
    s.p.file = filename;
    s.p.err = &local;
    s.unit = 1.0;
    s.ov = ov;
    s.nov = nov;
    s.j = mg_joint_new();
    s.ov_used = calloc(nov ? nov : 1, sizeof *s.ov_used);
    mg_status st;
    if (!s.j || !s.ov_used) {
        st = mg_fail(&local, MG_ERR_NOMEM, filename, 0, 0, "out of memory");
    } else {
        mx_lex_init(&s.p.lx, text, len, filename);
        st = parse_file(&s);
    }
    for (size_t i = 0; i < s.p.nsyms; i++) {
        free(s.p.syms[i].name);
        mx_value_free(&s.p.syms[i].val);
    }
    free(s.p.syms);
    mx_map_free(&s.p.symmap);
    mx_map_free(&s.parts);
    free(s.part_at);
    free(s.state_at);
    free(s.ov_used);
    if (st != MG_OK) {
        mg_joint_free(s.j);
        if (local.code == MG_OK)
            mg_fail(&local, st, filename, 0, 0, "parse failed");
        if (err)
            *err = local;
        return st;
    }
    *out = s.j;
    return MG_OK;
}

mg_status mg_mxg_load(const char *path, const mg_override *ov, size_t nov, mg_joint **out,
                      mg_error *err)
{
    if (out)
        *out = NULL;
    char *text = NULL;
    size_t len = 0;
    mg_status st = mg_read_file(path, &text, &len, err);
    if (st != MG_OK)
        return st;
    st = mg_mxg_parse(text, len, path, ov, nov, out, err);
    free(text);
    return st;
}
