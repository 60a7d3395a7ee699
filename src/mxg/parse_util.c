/* MXG parser plumbing: values, the name table, token stepping, errors, suggestions,
 * call arguments. */
#include "parse.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- values ---- */

void mx_value_free(mx_value *v)
{
    if (!v)
        return;
    if (v->k == MX_LIST) {
        for (size_t i = 0; i < v->nitems; i++)
            mx_value_free(&v->items[i]);
        free(v->items);
    }
    mg_csg_free(v->shape);
    v->items = NULL;
    v->nitems = 0;
    v->shape = NULL;
    v->k = MX_NUM;
}

mg_status mx_value_copy(mx_value *dst, const mx_value *src)
{
    *dst = *src;
    dst->items = NULL;
    dst->shape = NULL;
    if (src->k == MX_SHAPE) {
        dst->shape = mg_csg_clone(src->shape);
        if (!dst->shape) {
            dst->k = MX_NUM;
            return MG_ERR_NOMEM;
        }
    } else if (src->k == MX_LIST) {
        dst->nitems = 0;
        dst->items = calloc(src->nitems ? src->nitems : 1, sizeof *dst->items);
        if (!dst->items) {
            dst->k = MX_NUM;
            return MG_ERR_NOMEM;
        }
        for (size_t i = 0; i < src->nitems; i++) {
            if (mx_value_copy(&dst->items[i], &src->items[i]) != MG_OK) {
                mx_value_free(dst);
                return MG_ERR_NOMEM;
            }
            dst->nitems++;
        }
    }
    return MG_OK;
}

void mx_value_type(const mx_value *v, char *buf, size_t cap)
{
    switch (v->k) {
    case MX_NUM:
        snprintf(buf, cap, "a number");
        break;
    case MX_VEC:
        snprintf(buf, cap, "a %d-vector", v->n);
        break;
    case MX_LIST:
        snprintf(buf, cap, "a list of %zu items", v->nitems);
        break;
    case MX_SHAPE:
        snprintf(buf, cap, "a shape");
        break;
    }
}

/* ---- hash table ---- */

static uint64_t hash_bytes(const char *s, size_t len)
{
    uint64_t h = 1469598103934665603ULL;
    for (size_t i = 0; i < len; i++) {
        h ^= (unsigned char)s[i];
        h *= 1099511628211ULL;
    }
    return h;
}

bool mx_map_get(const mx_map *m, const char *key, size_t len, size_t *val)
{
    if (!m->cap)
        return false;
    uint64_t h = hash_bytes(key, len);
    for (size_t i = (size_t)h & (m->cap - 1);; i = (i + 1) & (m->cap - 1)) {
        const mx_map_entry *e = &m->e[i];
        if (!e->key)
            return false;
        if (e->hash == h && e->len == len && memcmp(e->key, key, len) == 0) {
            if (val)
                *val = e->val;
            return true;
        }
    }
}

static void map_insert(mx_map_entry *tab, size_t cap, mx_map_entry ent)
{
    for (size_t i = (size_t)ent.hash & (cap - 1);; i = (i + 1) & (cap - 1)) {
        if (!tab[i].key) {
            tab[i] = ent;
            return;
        }
    }
}

mg_status mx_map_put(mx_map *m, const char *key, size_t len, size_t val)
{
    if ((m->n + 1) * 2 > m->cap) {
        size_t nc = m->cap ? m->cap * 2 : 16;
        mx_map_entry *t = calloc(nc, sizeof *t);
        if (!t)
            return MG_ERR_NOMEM;
        for (size_t i = 0; i < m->cap; i++)
            if (m->e[i].key)
                map_insert(t, nc, m->e[i]);
        free(m->e);
        m->e = t;
        m->cap = nc;
    }
    mx_map_entry ent = {malloc(len + 1), len, hash_bytes(key, len), val};
    if (!ent.key)
        return MG_ERR_NOMEM;
    memcpy(ent.key, key, len);
    ent.key[len] = '\0';
    map_insert(m->e, m->cap, ent);
    m->n++;
    return MG_OK;
}

void mx_map_free(mx_map *m)
{
    for (size_t i = 0; i < m->cap; i++)
        free(m->e[i].key);
    free(m->e);
    m->e = NULL;
    m->cap = m->n = 0;
}

/* ---- tokens and errors ---- */

mg_status mx_fail(mx_parser *p, int line, int col, const char *fmt, ...)
{
    if (line <= 0)
        line = 1;
    if (col <= 0)
        col = 1;
    if (p->has_lexerr &&
        (line > p->lexerr.line || (line == p->lexerr.line && col >= p->lexerr.col))) {
        *p->err = p->lexerr; /* the lexical error comes first in the text */
        return MG_ERR_INPUT;
    }
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return mg_fail(p->err, MG_ERR_INPUT, p->file, line, col, "%s", msg);
}

mg_status mx_charge(mx_parser *p, size_t n, int line, int col)
{
    if (n > MX_MAX_WORK || p->work > MX_MAX_WORK - n)
        return mx_fail(p, line, col,
                       "the shapes and point lists are too large (more than %u vertices and "
                       "items made or copied in all)",
                       MX_MAX_WORK);
    p->work += n;
    return MG_OK;
}

/* Lex one token into *t; a lexical error turns into an MG_TK_ERROR token. */
static mg_status lex_into(mx_parser *p, mg_token *t)
{
    mg_error e;
    mg_error_clear(&e);
    mg_status s = mx_lex_next(&p->lx, t, &e);
    if (s == MG_OK)
        return MG_OK;
    if (s != MG_ERR_INPUT) {
        *p->err = e;
        return s;
    }
    p->lexerr = e;
    p->has_lexerr = true;
    memset(t, 0, sizeof *t);
    t->kind = MG_TK_ERROR;
    t->line = e.line;
    t->col = e.col;
    t->start = p->lx.src + p->lx.pos;
    return MG_OK;
}

mg_status mx_advance(mx_parser *p)
{
    if (p->cur.kind == MG_TK_ERROR && p->has_lexerr) {
        *p->err = p->lexerr; /* never step over a lexical error */
        return MG_ERR_INPUT;
    }
    if (p->has_nxt) {
        p->cur = p->nxt;
        p->has_nxt = false;
        return MG_OK;
    }
    return lex_into(p, &p->cur);
}

mg_status mx_peek(mx_parser *p, const mg_token **out)
{
    if (p->cur.kind == MG_TK_ERROR) {
        *out = &p->cur;
        return MG_OK;
    }
    if (!p->has_nxt) {
        mg_status s = lex_into(p, &p->nxt);
        if (s != MG_OK)
            return s;
        p->has_nxt = true;
    }
    *out = &p->nxt;
    return MG_OK;
}

mg_status mx_expect(mx_parser *p, mg_tok_kind k, const char *what)
{
    if (p->cur.kind != k) {
        char d[80];
        mx_tok_describe(&p->cur, d, sizeof d);
        return mx_fail(p, p->cur.line, p->cur.col, "expected %s, found %s",
                       what ? what : mx_tok_kind_text(k), d);
    }
    return mx_advance(p);
}

bool mx_is_ident(const mg_token *t, const char *word)
{
    size_t n = strlen(word);
    return t->kind == MG_TK_IDENT && t->len == n && memcmp(t->start, word, n) == 0;
}

void mx_quote(char *buf, size_t cap, const char *s, size_t len)
{
    if (len > 40)
        snprintf(buf, cap, "'%.40s...'", s);
    else
        snprintf(buf, cap, "'%.*s'", (int)len, s);
}

/* Optimal-string-alignment distance (Levenshtein plus adjacent transpositions). */
static size_t edit_distance(const char *a, size_t la, const char *b, size_t lb)
{
    size_t d[65][65];
    for (size_t i = 0; i <= la; i++)
        d[i][0] = i;
    for (size_t j = 0; j <= lb; j++)
        d[0][j] = j;
    for (size_t i = 1; i <= la; i++)
        for (size_t j = 1; j <= lb; j++) {
            size_t best = d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
            if (d[i - 1][j] + 1 < best)
                best = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < best)
                best = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < best)
                best = d[i - 2][j - 2] + 1;
            d[i][j] = best;
        }
    return d[la][lb];
}

static bool better(const char *s, size_t len, const char *c, size_t *bestd)
{
    size_t lc = strlen(c);
    if (lc > 64 || lc == 0)
        return false;
    size_t d = edit_distance(s, len, c, lc);
    size_t limit = len <= 3 ? 1 : 2;
    if (d <= limit && d < *bestd && d < (lc > len ? lc : len)) {
        *bestd = d;
        return true;
    }
    return false;
}

const char *mx_suggest(const char *s, size_t len, const char *const *cands, size_t ncands)
{
    if (len == 0 || len > 64)
        return NULL;
    const char *best = NULL;
    size_t bestd = (size_t)-1;
    for (size_t i = 0; i < ncands; i++)
        if (cands[i] && better(s, len, cands[i], &bestd))
            best = cands[i];
    return best;
}

const char *mx_suggest_sym(const mx_parser *p, const char *s, size_t len)
{
    if (len == 0 || len > 64 || p->nsyms > 20000)
        return NULL;
    const char *best = NULL;
    size_t bestd = (size_t)-1;
    for (size_t i = 0; i < p->nsyms; i++)
        if (better(s, len, p->syms[i].name, &bestd))
            best = p->syms[i].name;
    return best;
}

/* ---- call arguments ---- */

void mx_args_free(mx_args *args)
{
    for (size_t i = 0; i < args->n; i++)
        mx_value_free(&args->a[i].v);
    free(args->a);
    args->a = NULL;
    args->n = args->cap = 0;
}

mg_status mx_parse_args(mx_parser *p, mx_args *args)
{
    mg_status s = mx_expect(p, MG_TK_LPAREN, NULL);
    bool named_seen = false;
    while (s == MG_OK && p->cur.kind != MG_TK_RPAREN) {
        mx_arg a;
        memset(&a, 0, sizeof a);
        a.line = p->cur.line;
        a.col = p->cur.col;
        if (p->cur.kind == MG_TK_IDENT) {
            const mg_token *nx;
            if ((s = mx_peek(p, &nx)) != MG_OK)
                break;
            if (nx->kind == MG_TK_ASSIGN) {
                a.name = p->cur.start;
                a.nlen = p->cur.len;
                named_seen = true;
                if ((s = mx_advance(p)) != MG_OK || (s = mx_advance(p)) != MG_OK)
                    break;
            }
        }
        if (!a.name && named_seen) {
            s = mx_fail(p, a.line, a.col, "%s(): positional argument after a named one",
                        args->fname);
            break;
        }
        if ((s = mx_expr(p, &a.v)) != MG_OK)
            break;
        if (args->n == args->cap) {
            size_t nc = args->cap ? args->cap * 2 : 4;
            mx_arg *na = realloc(args->a, nc * sizeof *na);
            if (!na) {
                mx_value_free(&a.v);
                s = mg_fail(p->err, MG_ERR_NOMEM, p->file, a.line, a.col, "out of memory");
                break;
            }
            args->a = na;
            args->cap = nc;
        }
        args->a[args->n++] = a;
        if (p->cur.kind == MG_TK_COMMA) {
            s = mx_advance(p);
        } else if (p->cur.kind != MG_TK_RPAREN) {
            char d[80];
            mx_tok_describe(&p->cur, d, sizeof d);
            s = mx_fail(p, p->cur.line, p->cur.col,
                        "expected ',' or ')' in the arguments of %s(), found %s", args->fname, d);
        }
    }
    if (s == MG_OK)
        s = mx_advance(p); /* ')' */
    return s;
}

mg_status mx_bind(mx_parser *p, mx_args *args, const char *const *names, size_t nnames,
                  size_t npos, mx_value **slots)
{
    for (size_t i = 0; i < nnames; i++)
        slots[i] = NULL;
    size_t pos = 0;
    for (size_t i = 0; i < args->n; i++) {
        mx_arg *a = &args->a[i];
        size_t idx = nnames;
        if (!a->name) {
            if (pos >= npos) {
                if (npos == 0)
                    return mx_fail(p, a->line, a->col, "%s() takes only named arguments",
                                   args->fname);
                size_t total = 0;
                for (size_t k = 0; k < args->n; k++)
                    total += args->a[k].name == NULL;
                return mx_fail(p, a->line, a->col,
                               "%s() takes at most %zu positional argument%s, got %zu",
                               args->fname, npos, npos == 1 ? "" : "s", total);
            }
            idx = pos++;
        } else {
            for (size_t k = 0; k < nnames; k++)
                if (strlen(names[k]) == a->nlen && memcmp(names[k], a->name, a->nlen) == 0)
                    idx = k;
            if (idx == nnames) {
                char q[64];
                mx_quote(q, sizeof q, a->name, a->nlen);
                const char *sug = mx_suggest(a->name, a->nlen, names, nnames);
                if (sug)
                    return mx_fail(p, a->line, a->col,
                                   "%s() has no argument named %s (did you mean '%s'?)",
                                   args->fname, q, sug);
                return mx_fail(p, a->line, a->col, "%s() has no argument named %s",
                               args->fname, q);
            }
        }
        if (slots[idx])
            return mx_fail(p, a->line, a->col, "%s() got argument '%s' twice", args->fname,
                           names[idx]);
        slots[idx] = &a->v;
    }
    return MG_OK;
}

static mg_status type_err(mx_parser *p, const mx_args *args, const char *what, const mx_value *v,
                          const char *want)
{
    char t[48];
    mx_value_type(v, t, sizeof t);
    return mx_fail(p, v->line, v->col, "%s() expects %s%s%s as %s, got %s", args->fname,
                   what[0] == '#' ? "" : "'", what[0] == '#' ? what + 1 : what,
                   what[0] == '#' ? "" : "'", want, t);
}

mg_status mx_want_num(mx_parser *p, const mx_args *args, const char *what, const mx_value *v,
                      double *out)
{
    if (v->k != MX_NUM)
        return type_err(p, args, what, v, "a number");
    *out = v->v[0];
    return MG_OK;
}

mg_status mx_want_vec(mx_parser *p, const mx_args *args, const char *what, const mx_value *v,
                      int n, double *out)
{
    if (v->k != MX_VEC || v->n != n)
        return type_err(p, args, what, v, n == 2 ? "a 2-vector" : "a 3-vector");
    for (int i = 0; i < n; i++)
        out[i] = v->v[i];
    return MG_OK;
}

mg_status mx_want_shape(mx_parser *p, const mx_args *args, const char *what, mx_value *v,
                        mg_csg **out)
{
    if (v->k != MX_SHAPE)
        return type_err(p, args, what, v, "a shape");
    *out = v->shape;
    v->shape = NULL;
    v->k = MX_NUM;
    return MG_OK;
}
