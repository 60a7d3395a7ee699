/* Validation of a joint design at r = 0: non-empty, connected parts, no overlap, no
 * enclosed voids, assemblable. Definitions: include/migumi/dataset.h. */
#include "an_internal.h"
#include "migumi/dataset.h"
#include "rows.h"

#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* grid origin offsets in cells, different per axis: cell centres and rows stay off round
 * coordinates and off diagonal planes such as a mitre z = y */
static const double GRID_PHASE[3] = {0.0137, 0.0291, 0.0419};

void mg_validate_opts_default(mg_validate_opts *o)
{
    memset(o, 0, sizeof *o);
    o->cell = 0.5;
    o->max_cells = 480;
    o->overlap_tol = 0.01;
    o->void_tol = 1.0;
    o->open_gap_tol = 0;
    o->assembly.step = 0.5;
    o->assembly.cell = 1.0;
    o->assembly.tol = 0.5;
    o->assembly.clearance = 1.0;
}

typedef struct vgrid {
    mg_vec3 lo;
    double h;
    long n[3];
    size_t ncells;
    uint16_t *mask;  /* parts whose membership contains the cell centre */
    uint8_t *stock;  /* number of stocks containing the centre (saturating) */
} vgrid;

static size_t cell_index(const vgrid *g, long i, long j, long k)
{
    return (size_t)i + (size_t)g->n[0] * ((size_t)j + (size_t)g->n[1] * (size_t)k);
}

typedef struct scratch {
    mg_ivals out, w1, w2, b;
    mg_eval_scratch sc;
} scratch;

static void scratch_free(scratch *s)
{
    mg_ivals_free(&s->out);
    mg_ivals_free(&s->w1);
    mg_ivals_free(&s->w2);
    mg_eval_scratch_free(&s->sc);
    mg_ivals_free(&s->b);
}

/* mark cell centres lo + (i + 0.5) h (0 <= i < n) inside the intervals */
static void mark_row(const mg_ivals *iv, double h, long n, size_t base, size_t stride,
                     uint16_t *mask, uint16_t bit, uint8_t *count)
{
    for (size_t q = 0; q < iv->n; q++) {
        double a = iv->t[2 * q] / h - 0.5, b = iv->t[2 * q + 1] / h - 0.5;
        if (b < 0 || a > (double)(n - 1))
            continue;
        long k0 = a <= 0 ? 0 : (long)ceil(a);
        long k1 = b >= (double)(n - 1) ? n - 1 : (long)floor(b);
        for (long k = k0; k <= k1; k++) {
            size_t c = base + (size_t)k * stride;
            if (mask)
                mask[c] |= bit;
            if (count && count[c] < 255)
                count[c]++;
        }
    }
}

static mg_status fill_grid(const mg_eval *a, vgrid *g, scratch *s, mg_error *err)
{
    /* rows along x */
    mg_vec3 d = {1, 0, 0};
    double len = (double)g->n[0] * g->h;
    for (long k = 0; k < g->n[2]; k++)
        for (long j = 0; j < g->n[1]; j++) {
            mg_vec3 p0 = {g->lo.x, g->lo.y + ((double)j + 0.5) * g->h, g->lo.z + ((double)k + 0.5) * g->h};
            size_t base = cell_index(g, 0, j, k);
            for (size_t p = 0; p < a->nparts; p++) {
                const mg_eval_part *pp = &a->parts[p];
                /* stock (assembled: world = part frame) */
                mg_status st = mg_prism_line(&pp->stock, p0, d, &s->w1, err);
                if (st)
                    return st;
                if (s->w1.n == 0)
                    continue;
                /* clip the stock to [0, len] in the same way as the part */
                mg_ivals_clear(&s->b);
                for (size_t q = 0; q < s->w1.n; q++) {
                    double lo = fmax(s->w1.t[2 * q], 0), hi = fmin(s->w1.t[2 * q + 1], len);
                    if (hi > lo && (st = mg_ivals_push(&s->b, lo, hi, err)))
                        return st;
                }
                mark_row(&s->b, g->h, g->n[0], base, 1, NULL, 0, g->stock);
                st = mg_eval_part_line_local(pp, p0, d, 0, len, &s->out, &s->sc, err);
                if (st)
                    return st;
                mark_row(&s->out, g->h, g->n[0], base, 1, g->mask, (uint16_t)(1u << p), NULL);
            }
        }
    return MG_OK;
}

/* Overlap volume of parts a and b: rows of spacing ~h in each axis direction over the
 * intersection of their stock boxes; the largest of the three integrals. */
static mg_status pair_overlap3(const mg_eval_part *pa, const mg_eval_part *pb, double h, double *vol,
                               scratch *s, mg_error *err)
{
    *vol = 0;
    mg_vec3 lo, hi;
    for (int k = 0; k < 3; k++) {
        double l = fmax(mg_v3_get(pa->lo, k), mg_v3_get(pb->lo, k));
        double u = fmin(mg_v3_get(pa->hi, k), mg_v3_get(pb->hi, k));
        if (!(u - l > 1e-9))
            return MG_OK;
        mg_v3_set(&lo, k, l);
        mg_v3_set(&hi, k, u);
    }
    for (int ax = 0; ax < 3; ax++) {
        an_rows r;
        an_rows_init(&r, lo, hi, ax, h);
        double sum = 0;
        for (long i = 0; i < r.nu; i++)
            for (long k = 0; k < r.nv; k++) {
                mg_vec3 p0 = an_rows_start(&r, (double)i + 0.5 + GRID_PHASE[r.u],
                                           (double)k + 0.5 + 2 * GRID_PHASE[r.v] + 0.1);
                mg_status st = mg_eval_part_line_local(pa, p0, r.d, 0, r.len, &s->out, &s->sc, err);
                if (st)
                    return st;
                if (s->out.n == 0)
                    continue;
                mg_ivals keep = s->out;
                s->out = s->b;
                s->b = keep;
                st = mg_eval_part_line_local(pb, p0, r.d, 0, r.len, &s->out, &s->sc, err);
                if (st)
                    return st;
                sum += an_ivals_overlap(&s->b, &s->out);
            }
        double vv = sum * r.hu * r.hv;
        if (vv > *vol)
            *vol = vv;
    }
    return MG_OK;
}

/* 6-connected flood fill from seed over cells where pass(c) holds; labels with `lab`. */
typedef bool (*pass_fn)(const vgrid *g, size_t c, uint16_t bit);

static bool pass_part(const vgrid *g, size_t c, uint16_t bit) { return (g->mask[c] & bit) != 0; }
static bool pass_empty(const vgrid *g, size_t c, uint16_t bit)
{
    (void)bit;
    return g->mask[c] == 0;
}

static size_t flood(const vgrid *g, size_t seed, pass_fn pass, uint16_t bit, int32_t *label,
                    int32_t lab, size_t *queue)
{
    size_t head = 0, tail = 0, count = 0;
    queue[tail++] = seed;
    label[seed] = lab;
    size_t sx = 1, sy = (size_t)g->n[0], sz = (size_t)g->n[0] * (size_t)g->n[1];
    while (head < tail) {
        size_t c = queue[head++];
        count++;
        long i = (long)(c % (size_t)g->n[0]);
        long j = (long)((c / sy) % (size_t)g->n[1]);
        long k = (long)(c / sz);
        size_t nb[6];
        int nn = 0;
        if (i > 0)
            nb[nn++] = c - sx;
        if (i + 1 < g->n[0])
            nb[nn++] = c + sx;
        if (j > 0)
            nb[nn++] = c - sy;
        if (j + 1 < g->n[1])
            nb[nn++] = c + sy;
        if (k > 0)
            nb[nn++] = c - sz;
        if (k + 1 < g->n[2])
            nb[nn++] = c + sz;
        for (int q = 0; q < nn; q++) {
            size_t e = nb[q];
            if (label[e] == 0 && pass(g, e, bit)) {
                label[e] = lab;
                queue[tail++] = e;
            }
        }
    }
    return count;
}

static mg_vec3 cell_centre(const vgrid *g, size_t c)
{
    long i = (long)(c % (size_t)g->n[0]);
    long j = (long)((c / (size_t)g->n[0]) % (size_t)g->n[1]);
    long k = (long)(c / ((size_t)g->n[0] * (size_t)g->n[1]));
    return (mg_vec3){g->lo.x + ((double)i + 0.5) * g->h, g->lo.y + ((double)j + 0.5) * g->h,
                     g->lo.z + ((double)k + 0.5) * g->h};
}

static const char *pname(const mg_joint *j, size_t i)
{
    return j->parts[i].name ? j->parts[i].name : "?";
}

mg_status mg_validate_joint(const mg_joint *j, const mg_validate_opts *opt, mg_validation *out,
                            mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_validate_opts o;
    mg_validate_opts_default(&o);
    if (opt) {
        if (opt->cell > 0)
            o.cell = opt->cell;
        if (opt->max_cells > 0)
            o.max_cells = opt->max_cells;
        if (opt->overlap_tol > 0)
            o.overlap_tol = opt->overlap_tol;
        if (opt->void_tol > 0)
            o.void_tol = opt->void_tol;
        o.open_gap_tol = opt->open_gap_tol;
        o.skip_assembly = opt->skip_assembly;
        o.assembly = opt->assembly;
    }
    if (!j || j->nparts == 0)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "joint has no parts");
    if (j->nparts > MG_VALIDATE_MAX_PARTS)
        return mg_fail(err, MG_ERR_UNSUPPORTED, NULL, 0, 0, "validation handles at most %d parts (joint has %zu)",
                       MG_VALIDATE_MAX_PARTS, j->nparts);
    out->nparts = j->nparts;
    mg_eval *a = NULL;
    mg_status st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &a, err);
    if (st)
        return st;

    /* grid over the stocks' bounding box, one cell of margin */
    mg_vec3 blo = {INFINITY, INFINITY, INFINITY}, bhi = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t p = 0; p < a->nparts; p++)
        for (int k = 0; k < 3; k++) {
            mg_v3_set(&blo, k, fmin(mg_v3_get(blo, k), mg_v3_get(a->parts[p].lo, k)));
            mg_v3_set(&bhi, k, fmax(mg_v3_get(bhi, k), mg_v3_get(a->parts[p].hi, k)));
        }
    double longest = fmax(bhi.x - blo.x, fmax(bhi.y - blo.y, bhi.z - blo.z));
    if (!isfinite(longest) || !(longest > 0)) {
        mg_eval_free(a);
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "joint has an empty or unbounded stock");
    }
    double h = fmax(o.cell, longest / (double)o.max_cells);
    vgrid g = {0};
    for (;;) { /* at most 2^25 cells (~500 MB of work arrays) */
        g.h = h;
        for (int k = 0; k < 3; k++) {
            double l = mg_v3_get(blo, k) - (1 + GRID_PHASE[k]) * h;
            mg_v3_set(&g.lo, k, l);
            g.n[k] = (long)ceil((mg_v3_get(bhi, k) - l) / h) + 1;
            out->grid[k] = (int)g.n[k];
        }
        g.ncells = (size_t)g.n[0] * (size_t)g.n[1] * (size_t)g.n[2];
        if (g.ncells <= ((size_t)1 << 25))
            break;
        h *= 1.25;
    }
    out->cell = h;
    g.mask = calloc(g.ncells, sizeof *g.mask);
    g.stock = calloc(g.ncells, 1);
    int32_t *label = calloc(g.ncells, sizeof *label);
    size_t *queue = malloc(g.ncells * sizeof *queue);
    scratch s = {0};
    if (!g.mask || !g.stock || !label || !queue) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (%zu cells)", g.ncells);
        goto done;
    }
    st = fill_grid(a, &g, &s, err);
    if (st)
        goto done;
    double cv = h * h * h;

    /* parts: non-empty, connected */
    out->nonempty = out->connected = true;
    for (size_t p = 0; p < a->nparts; p++) {
        uint16_t bit = (uint16_t)(1u << p);
        memset(label, 0, g.ncells * sizeof *label);
        mg_part_validation *pv = &out->parts[p];
        size_t largest = 0;
        int32_t lab = 0;
        for (size_t c = 0; c < g.ncells; c++) {
            if (!(g.mask[c] & bit) || label[c])
                continue;
            size_t n = flood(&g, c, pass_part, bit, label, ++lab, queue);
            pv->cells += n;
            if (n > largest)
                largest = n;
        }
        pv->components = (size_t)lab;
        pv->volume = (double)pv->cells * cv;
        pv->stray = (double)(pv->cells - largest) * cv;
        if (pv->cells == 0) {
            if (out->nonempty && !out->reason[0])
                snprintf(out->reason, sizeof out->reason, "part %s is empty", pname(j, p));
            out->nonempty = false;
        } else if (pv->components > 1) {
            if (out->connected && !out->reason[0])
                snprintf(out->reason, sizeof out->reason,
                         "part %s has %zu separate pieces (%.3g mm^3 outside the largest)",
                         pname(j, p), pv->components, pv->stray);
            out->connected = false;
        }
    }

    /* overlap */
    for (size_t p = 0; p < a->nparts; p++)
        for (size_t q = p + 1; q < a->nparts; q++) {
            double v;
            st = pair_overlap3(&a->parts[p], &a->parts[q], h, &v, &s, err);
            if (st)
                goto done;
            out->total_overlap += v;
            if (v > out->overlap) {
                out->overlap = v;
                out->overlap_a = p;
                out->overlap_b = q;
            }
        }
    out->overlap_ok = out->overlap <= o.overlap_tol;
    if (!out->overlap_ok && !out->reason[0])
        snprintf(out->reason, sizeof out->reason, "parts %s and %s overlap by %.4g mm^3",
                 pname(j, out->overlap_a), pname(j, out->overlap_b), out->overlap);

    /* voids: empty cells not reachable from the grid border through empty cells */
    memset(label, 0, g.ncells * sizeof *label);
    for (long k = 0; k < g.n[2]; k++)
        for (long jj = 0; jj < g.n[1]; jj++)
            for (long i = 0; i < g.n[0]; i++) {
                if (i != 0 && i != g.n[0] - 1 && jj != 0 && jj != g.n[1] - 1 && k != 0 && k != g.n[2] - 1)
                    continue;
                size_t c = cell_index(&g, i, jj, k);
                if (!label[c] && g.mask[c] == 0)
                    flood(&g, c, pass_empty, 0, label, 1, queue);
            }
    size_t nvoid = 0, ngap = 0, nenv = 0, njr = 0;
    bool have_void = false, have_gap = false;
    for (size_t c = 0; c < g.ncells; c++) {
        if (g.stock[c] == 0)
            continue;
        nenv++;
        if (g.stock[c] >= 2)
            njr++;
        if (g.mask[c] != 0)
            continue;
        if (!label[c]) {
            if (!have_void)
                out->void_where = cell_centre(&g, c);
            have_void = true;
            nvoid++;
        } else if (g.stock[c] >= 2) {
            if (!have_gap)
                out->gap_where = cell_centre(&g, c);
            have_gap = true;
            ngap++;
        }
    }
    out->envelope = (double)nenv * cv;
    out->joint_region = (double)njr * cv;
    out->void_volume = (double)nvoid * cv;
    out->open_gap = (double)ngap * cv;
    out->voids_ok = out->void_volume <= o.void_tol && (o.open_gap_tol <= 0 || out->open_gap <= o.open_gap_tol);
    if (!out->voids_ok && !out->reason[0]) {
        if (out->void_volume > o.void_tol)
            snprintf(out->reason, sizeof out->reason,
                     "enclosed void of %.4g mm^3 (e.g. at [%.2f, %.2f, %.2f])", out->void_volume,
                     out->void_where.x, out->void_where.y, out->void_where.z);
        else
            snprintf(out->reason, sizeof out->reason,
                     "open gap of %.4g mm^3 in the joint region (e.g. at [%.2f, %.2f, %.2f])",
                     out->open_gap, out->gap_where.x, out->gap_where.y, out->gap_where.z);
    }

    /* assembly */
    bool asm_ok = true;
    if (!o.skip_assembly) {
        st = mg_assembly_check(j, &o.assembly, &out->assembly, err);
        if (st)
            goto done;
        out->assembly_checked = true;
        const mg_assembly_report *r = &out->assembly;
        asm_ok = r->ok;
        if (!asm_ok && !out->reason[0]) {
            if (!r->has_states)
                snprintf(out->reason, sizeof out->reason, "no assembly states");
            else if (r->collision)
                snprintf(out->reason, sizeof out->reason,
                         "assembly: %s and %s collide (%.3g mm^3) at %.0f%% of state %g -> %g",
                         pname(j, r->a), pname(j, r->b), r->overlap, 100 * r->fraction,
                         r->from_key, r->to_key);
            else
                snprintf(out->reason, sizeof out->reason,
                         "assembly: %s and %s are still %s at the last state",
                         pname(j, r->sep_a), pname(j, r->sep_b),
                         r->sep_distance > 0 ? "close" : "in contact");
        }
    }
    out->ok = out->nonempty && out->connected && out->overlap_ok && out->voids_ok && asm_ok;

done:
    scratch_free(&s);
    free(queue);
    free(label);
    free(g.mask);
    free(g.stock);
    mg_eval_free(a);
    return st;
}

/* ---------------------------------------------------------------- dataset helpers */

size_t mg_joint_cut_count(const mg_joint *j)
{
    size_t n = 0;
    for (size_t p = 0; p < j->nparts; p++)
        n += j->parts[p].ncuts;
    return n;
}

size_t mg_joint_directions(const mg_joint *j)
{
    size_t total = mg_joint_cut_count(j), n = 0;
    mg_vec3 *dirs = malloc((total ? total : 1) * sizeof *dirs);
    if (!dirs)
        return 0;
    for (size_t p = 0; p < j->nparts; p++)
        for (size_t c = 0; c < j->parts[p].ncuts; c++) {
            mg_vec3 v = j->parts[p].cuts[c].frame.n;
            double l = sqrt(mg_v3_dot(v, v));
            if (!(l > 0))
                continue;
            v = mg_v3_scale(v, 1 / l);
            bool seen = false;
            for (size_t q = 0; q < n && !seen; q++) {
                mg_vec3 e = mg_v3_sub(dirs[q], v);
                seen = mg_v3_dot(e, e) < 1e-12;
            }
            if (!seen)
                dirs[n++] = v;
        }
    free(dirs);
    return n;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

void mg_free_joint_files(char **paths, size_t n)
{
    if (!paths)
        return;
    for (size_t i = 0; i < n; i++)
        free(paths[i]);
    free(paths);
}

mg_status mg_list_joint_files(const char *dir, char ***paths, size_t *n, mg_error *err)
{
    *paths = NULL;
    *n = 0;
    DIR *d = opendir(dir);
    if (!d)
        return mg_fail(err, MG_ERR_IO, dir, 0, 0, "cannot open directory");
    char **v = NULL;
    size_t cnt = 0, cap = 0;
    mg_status st = MG_OK;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        size_t l = strlen(e->d_name);
        if (l <= 4 || strcmp(e->d_name + l - 4, ".mxg") != 0 || e->d_name[0] == '.')
            continue;
        if (cnt == cap) {
            size_t nc = cap ? 2 * cap : 32;
            char **nv = realloc(v, nc * sizeof *nv);
            if (!nv) {
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                break;
            }
            v = nv;
            cap = nc;
        }
        size_t dl = strlen(dir);
        char *pth = malloc(dl + l + 2);
        if (!pth) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            break;
        }
        memcpy(pth, dir, dl);
        size_t o = dl;
        if (dl == 0 || dir[dl - 1] != '/')
            pth[o++] = '/';
        memcpy(pth + o, e->d_name, l + 1);
        v[cnt++] = pth;
    }
    closedir(d);
    if (st) {
        mg_free_joint_files(v, cnt);
        return st;
    }
    if (cnt)
        qsort(v, cnt, sizeof *v, cmp_str);
    *paths = v;
    *n = cnt;
    return MG_OK;
}
