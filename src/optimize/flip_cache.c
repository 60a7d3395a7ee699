/* A memo of part sections for the flip stage (flip.h, opt_sec_cache).
 *
 * The stage asks for the same section many times: the trial depths of a new cut share
 * their event heights, a pass that grows nothing repeats the heights of the one
 * before, the relief pass those of the last pass, and the design never changes. A
 * section is a pure function of the part's prisms (frames, extents, profiles) and the
 * plane, so an entry is keyed by a 128-bit digest of exactly those inputs (and the part's
 * placement): a hit returns a copy of the very shape mg_eval_part_section made, so the
 * results do not change. Empty prisms do not enter the digest (they cut nothing: a
 * trial prism that is added and taken off again leaves the key as it was). When the
 * entries hold more than OPT_SEC_CACHE_VERTS vertices the memo starts again empty. */
#include "optimize/flip.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define OPT_SEC_CACHE_VERTS ((size_t)8 << 20) /* about 200 MB of vertices */
#define OPT_SEC_CACHE_BUCKETS 4096            /* a power of two */

typedef struct sec_entry {
    uint64_t k1, k2;
    mg_shape shape[OPT_MEMO_SHAPES];
    struct sec_entry *next;
} sec_entry;

struct opt_sec_cache {
    sec_entry *bucket[OPT_SEC_CACHE_BUCKETS];
    size_t verts;
    size_t hits, misses;
};

typedef opt_digest digest;

static uint64_t mix64(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

void opt_digest_word(opt_digest *d, uint64_t w)
{
    d->a = mix64(d->a ^ w) + 0x9e3779b97f4a7c15ULL;
    d->b = (d->b ^ mix64(w + 0x632be59bd9b4e019ULL)) * 0x100000001b3ULL;
}

void opt_digest_double(opt_digest *d, double x)
{
    uint64_t w;
    memcpy(&w, &x, sizeof w);
    opt_digest_word(d, w);
}

static void dg_doubles(digest *d, const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        opt_digest_double(d, x[i]);
}

void opt_digest_frame(opt_digest *d, const mg_frame *f)
{
    const double v[12] = {f->origin.x, f->origin.y, f->origin.z, f->u.x, f->u.y, f->u.z,
                          f->v.x,      f->v.y,      f->v.z,      f->n.x, f->n.y, f->n.z};
    dg_doubles(d, v, 12);
}

void opt_digest_prism(opt_digest *d, const mg_prism *pr)
{
    if (pr->shape.n == 0)
        return;
    opt_digest_frame(d, &pr->frame);
    opt_digest_double(d, pr->zlo);
    opt_digest_double(d, pr->zhi);
    opt_digest_shape(d, &pr->shape);
}

void opt_digest_shape(opt_digest *d, const mg_shape *s)
{
    opt_digest_word(d, s->n);
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        opt_digest_word(d, lp->n);
        for (size_t i = 0; i < lp->n; i++) {
            const double v[3] = {lp->v[i].x, lp->v[i].y, lp->v[i].bulge};
            dg_doubles(d, v, 3);
        }
    }
}

opt_digest opt_digest_start(uint64_t tag)
{
    opt_digest d = {0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL};
    opt_digest_word(&d, tag);
    return d;
}

void opt_digest_part(opt_digest *d, const mg_eval_part *p)
{
    for (int i = 0; i < 3; i++)
        dg_doubles(d, p->inv.rot[i], 3);
    const double t[3] = {p->inv.t.x, p->inv.t.y, p->inv.t.z};
    dg_doubles(d, t, 3);
    const double box[6] = {p->lo.x, p->lo.y, p->lo.z, p->hi.x, p->hi.y, p->hi.z};
    dg_doubles(d, box, 6);
    opt_digest_prism(d, &p->stock);
    opt_digest_word(d, 0xffffffffffffffffULL); /* the stock apart from the cuts */
    for (size_t c = 0; c < p->ncuts; c++)
        opt_digest_prism(d, &p->cuts[c]);
}

static digest section_key(const mg_eval_part *p, const mg_frame *plane, double tol)
{
    digest d = opt_digest_start(1);
    opt_digest_frame(&d, plane);
    opt_digest_double(&d, tol);
    opt_digest_part(&d, p);
    return d;
}

opt_sec_cache *opt_sec_cache_new(void) { return calloc(1, sizeof(opt_sec_cache)); }

static void cache_clear(opt_sec_cache *c)
{
    for (size_t b = 0; b < OPT_SEC_CACHE_BUCKETS; b++) {
        for (sec_entry *e = c->bucket[b], *nx; e; e = nx) {
            nx = e->next;
            for (int k = 0; k < OPT_MEMO_SHAPES; k++)
                mg_shape_free(&e->shape[k]);
            free(e);
        }
        c->bucket[b] = NULL;
    }
    c->verts = 0;
}

void opt_sec_cache_free(opt_sec_cache *c)
{
    if (!c)
        return;
    cache_clear(c);
    free(c);
}

static size_t shape_verts(const mg_shape *s)
{
    size_t n = 0;
    for (size_t l = 0; l < s->n; l++)
        n += s->loops[l].n;
    return n;
}

const mg_shape *opt_memo_get(opt_sec_cache *c, opt_digest key)
{
    if (!c)
        return NULL;
    for (sec_entry *e = c->bucket[key.a & (OPT_SEC_CACHE_BUCKETS - 1)]; e; e = e->next)
        if (e->k1 == key.a && e->k2 == key.b) {
            c->hits++;
            return e->shape;
        }
    c->misses++;
    return NULL;
}

void opt_memo_put(opt_sec_cache *c, opt_digest key, const mg_shape *v)
{
    if (!c)
        return;
    size_t nv = 0;
    for (int k = 0; k < OPT_MEMO_SHAPES; k++)
        nv += shape_verts(&v[k]) + 1;
    if (c->verts + nv > OPT_SEC_CACHE_VERTS) {
        cache_clear(c);
        if (nv > OPT_SEC_CACHE_VERTS)
            return;
    }
    sec_entry *e = calloc(1, sizeof *e);
    if (!e)
        return; /* a memo that cannot grow only costs time */
    for (int k = 0; k < OPT_MEMO_SHAPES; k++) {
        mg_error err;
        if (v[k].n && mg_shape_copy(&e->shape[k], &v[k], &err) != MG_OK) {
            for (int q = 0; q < OPT_MEMO_SHAPES; q++)
                mg_shape_free(&e->shape[q]);
            free(e);
            return;
        }
    }
    e->k1 = key.a;
    e->k2 = key.b;
    sec_entry **slot = &c->bucket[key.a & (OPT_SEC_CACHE_BUCKETS - 1)];
    e->next = *slot;
    *slot = e;
    c->verts += nv;
}

mg_status opt_section(opt_sec_cache *c, const mg_eval_part *p, const mg_frame *plane, double tol, mg_shape *out,
                      mg_error *err)
{
    if (!c)
        return mg_eval_part_section(p, plane, tol, out, err);
    memset(out, 0, sizeof *out);
    digest d = section_key(p, plane, tol);
    const mg_shape *hit = opt_memo_get(c, d);
    if (hit)
        return mg_shape_copy(out, &hit[0], err);
    mg_status st = mg_eval_part_section(p, plane, tol, out, err);
    if (!st) {
        mg_shape v[OPT_MEMO_SHAPES] = {*out};
        opt_memo_put(c, d, v);
    }
    return st;
}

void opt_sec_cache_stats(const opt_sec_cache *c, size_t *hits, size_t *misses)
{
    *hits = c ? c->hits : 0;
    *misses = c ? c->misses : 0;
}
