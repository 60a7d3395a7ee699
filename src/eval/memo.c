/* Memos of exact results (eval.h, mg_memo): part sections and the caller's own.
 *
 * The optimiser and the evaluation ask for the same sections many times: the trial
 * depths of a new cut share their event heights, a pass that grows nothing repeats the
 * heights of the one before, the relief pass those of the last pass; the evaluations of
 * the attempts and of the benchmark's methods slice the same design (and mostly the same
 * parts) at mostly the same heights. A section is a pure function of the part's prisms
 * (frames, extents, profiles), its placement and the plane, so an entry is keyed by a
 * 128-bit digest of exactly those inputs: a hit returns a copy of the very shape
 * mg_eval_part_section made, so results do not change. Empty prisms do not enter the
 * digest (they cut nothing: a trial prism added and taken off again leaves the key as
 * it was). When the entries would hold more than the memo's vertex budget it starts
 * again empty. Lookups and inserts are serialised (the evaluation slices in parallel). */
#include "migumi/eval.h"

#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MEMO_BUCKETS0 4096 /* the first table; a power of two, doubled as entries come */

typedef struct memo_entry {
    uint64_t k1, k2;
    mg_shape shape[MG_MEMO_SHAPES];
    struct memo_entry *next;
} memo_entry;

struct mg_memo {
    memo_entry **bucket; /* nbuckets chains; kept at most one entry per bucket on average
                          * (a fixed table made chains of tens on the longer runs) */
    size_t nbuckets, nentries;
    size_t verts, max_verts;
    size_t hits, misses;
};

typedef mg_digest digest;

void mg_digest_word(mg_digest *d, uint64_t w)
{
    d->a = mg_mix64(d->a ^ w) + 0x9e3779b97f4a7c15ULL;
    d->b = (d->b ^ mg_mix64(w + 0x632be59bd9b4e019ULL)) * 0x100000001b3ULL;
}

void mg_digest_double(mg_digest *d, double x)
{
    uint64_t w;
    memcpy(&w, &x, sizeof w);
    mg_digest_word(d, w);
}

static void dg_doubles(digest *d, const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        mg_digest_double(d, x[i]);
}

void mg_digest_frame(mg_digest *d, const mg_frame *f)
{
    const double v[12] = {f->origin.x, f->origin.y, f->origin.z, f->u.x, f->u.y, f->u.z,
                          f->v.x,      f->v.y,      f->v.z,      f->n.x, f->n.y, f->n.z};
    dg_doubles(d, v, 12);
}

void mg_digest_prism(mg_digest *d, const mg_prism *pr)
{
    if (pr->shape.n == 0)
        return;
    mg_digest_frame(d, &pr->frame);
    mg_digest_double(d, pr->zlo);
    mg_digest_double(d, pr->zhi);
    mg_digest_shape(d, &pr->shape);
}

void mg_digest_shape(mg_digest *d, const mg_shape *s)
{
    mg_digest_word(d, s->n);
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        mg_digest_word(d, lp->n);
        for (size_t i = 0; i < lp->n; i++) {
            const double v[3] = {lp->v[i].x, lp->v[i].y, lp->v[i].bulge};
            dg_doubles(d, v, 3);
        }
    }
}

mg_digest mg_digest_start(uint64_t tag)
{
    mg_digest d = {0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL};
    mg_digest_word(&d, tag);
    return d;
}

void mg_digest_part(mg_digest *d, const mg_eval_part *p)
{
    for (int i = 0; i < 3; i++)
        dg_doubles(d, p->inv.rot[i], 3);
    const double t[3] = {p->inv.t.x, p->inv.t.y, p->inv.t.z};
    dg_doubles(d, t, 3);
    const double box[6] = {p->lo.x, p->lo.y, p->lo.z, p->hi.x, p->hi.y, p->hi.z};
    dg_doubles(d, box, 6);
    mg_digest_prism(d, &p->stock);
    mg_digest_word(d, 0xffffffffffffffffULL); /* the stock apart from the cuts */
    for (size_t c = 0; c < p->ncuts; c++)
        mg_digest_prism(d, &p->cuts[c]);
}

static digest section_key(const mg_eval_part *p, const mg_frame *plane, double tol)
{
    digest d = mg_digest_start(1);
    mg_digest_frame(&d, plane);
    mg_digest_double(&d, tol);
    mg_digest_part(&d, p);
    return d;
}

mg_memo *mg_memo_new(size_t max_vertices)
{
    mg_memo *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->bucket = calloc(MEMO_BUCKETS0, sizeof *m->bucket);
    if (!m->bucket) {
        free(m);
        return NULL;
    }
    m->nbuckets = MEMO_BUCKETS0;
    m->max_verts = max_vertices;
    return m;
}

static void entry_free(memo_entry *e)
{
    for (int k = 0; k < MG_MEMO_SHAPES; k++)
        mg_shape_free(&e->shape[k]);
    free(e);
}

static void memo_clear(mg_memo *c)
{
    for (size_t b = 0; b < c->nbuckets; b++) {
        for (memo_entry *e = c->bucket[b], *nx; e; e = nx) {
            nx = e->next;
            entry_free(e);
        }
        c->bucket[b] = NULL;
    }
    c->verts = 0;
    c->nentries = 0;
}

/* Double the table (a failed allocation keeps the old one: only lookups get slower). */
static void memo_grow(mg_memo *c)
{
    size_t nb = 2 * c->nbuckets;
    memo_entry **b = calloc(nb, sizeof *b);
    if (!b)
        return;
    for (size_t i = 0; i < c->nbuckets; i++)
        for (memo_entry *e = c->bucket[i], *nx; e; e = nx) {
            nx = e->next;
            memo_entry **slot = &b[e->k1 & (nb - 1)];
            e->next = *slot;
            *slot = e;
        }
    free(c->bucket);
    c->bucket = b;
    c->nbuckets = nb;
}

void mg_memo_free(mg_memo *c)
{
    if (!c)
        return;
    memo_clear(c);
    free(c->bucket);
    free(c);
}

static memo_entry *find(mg_memo *c, mg_digest key)
{
    for (memo_entry *e = c->bucket[key.a & (c->nbuckets - 1)]; e; e = e->next)
        if (e->k1 == key.a && e->k2 == key.b)
            return e;
    return NULL;
}

bool mg_memo_get(mg_memo *c, mg_digest key, mg_shape out[MG_MEMO_SHAPES], mg_status *st, mg_error *err)
{
    *st = MG_OK;
    memset(out, 0, MG_MEMO_SHAPES * sizeof *out);
    if (!c)
        return false;
    bool hit = false;
#pragma omp critical(mg_memo_lock)
    {
        memo_entry *e = find(c, key);
        hit = e != NULL;
        c->hits += hit;
        c->misses += !hit;
        for (int k = 0; hit && k < MG_MEMO_SHAPES && !*st; k++)
            *st = mg_shape_copy(&out[k], &e->shape[k], err);
    }
    if (*st)
        for (int k = 0; k < MG_MEMO_SHAPES; k++)
            mg_shape_free(&out[k]);
    return hit;
}

void mg_memo_put(mg_memo *c, mg_digest key, const mg_shape v[MG_MEMO_SHAPES])
{
    if (!c)
        return;
    size_t nv = 0;
    for (int k = 0; k < MG_MEMO_SHAPES; k++)
        nv += mg_shape_vertex_count(&v[k]) + 1;
    if (nv > c->max_verts)
        return;
    memo_entry *e = calloc(1, sizeof *e);
    if (!e)
        return; /* a memo that cannot grow only costs time */
    for (int k = 0; k < MG_MEMO_SHAPES; k++) {
        mg_error err;
        if (v[k].n && mg_shape_copy(&e->shape[k], &v[k], &err) != MG_OK) {
            entry_free(e);
            return;
        }
    }
    e->k1 = key.a;
    e->k2 = key.b;
    bool dup = false;
#pragma omp critical(mg_memo_lock)
    {
        dup = find(c, key) != NULL; /* another thread made it meanwhile */
        if (!dup) {
            if (c->verts + nv > c->max_verts)
                memo_clear(c);
            if (c->nentries >= c->nbuckets)
                memo_grow(c);
            memo_entry **slot = &c->bucket[key.a & (c->nbuckets - 1)];
            e->next = *slot;
            *slot = e;
            c->verts += nv;
            c->nentries++;
        }
    }
    if (dup)
        entry_free(e);
}

void mg_memo_stats(const mg_memo *c, size_t *hits, size_t *misses)
{
    *hits = c ? c->hits : 0;
    *misses = c ? c->misses : 0;
}

mg_status mg_eval_part_section(const mg_eval_part *p, const mg_frame *plane, double flatten_tol, mg_shape *out,
                               mg_error *err)
{
    if (!p->memo)
        return mg_eval_part_section_direct(p, plane, flatten_tol, out, err);
    digest d = section_key(p, plane, flatten_tol);
    mg_shape v[MG_MEMO_SHAPES];
    mg_status st;
    if (mg_memo_get(p->memo, d, v, &st, err)) {
        *out = v[0];
        return st;
    }
    st = mg_eval_part_section_direct(p, plane, flatten_tol, out, err);
    if (!st) {
        v[0] = *out;
        mg_memo_put(p->memo, d, v);
    }
    return st;
}

void mg_eval_set_memo(mg_eval *e, mg_memo *m)
{
    for (size_t i = 0; e && i < e->nparts; i++)
        e->parts[i].memo = m;
}

mg_memo *mg_eval_memo(const mg_eval *e) { return e && e->nparts ? e->parts[0].memo : NULL; }
