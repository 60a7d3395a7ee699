/* libFuzzer harness: the whole pipeline on small inputs. Bytes as .mxg text; what parses
 * (and is small: at most 4 parts, 12 cuts, 400 profile vertices, extents within 1 m) is
 * evaluated once at the bit radius, each part meshed on a coarse grid (a mesh that comes
 * out must have a finite volume), and millability and coupling computed on a coarse voxel
 * grid. Every stage must succeed or
 * fail with a message; none may crash, leak or run past libFuzzer's -timeout / -rss_limit_mb
 * (make fuzz passes both).
 * Its inputs reach some 45 000 coverage features, and libFuzzer 14's entropic schedule
 * (the default) then spends three quarters of the time updating feature frequencies:
 * 4 ms per execution against 1.1 ms with the classic schedule, so make fuzz runs this
 * harness with that one.
 * fuzz-flags: -entropic=0
 * fuzz-seeds: joints/*.mxg tests/examples/*.mxg tests/data/reliability/*.mxg */
#include "migumi/analysis.h"
#include "migumi/mxg.h"
#include "migumi/solid.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Small enough that every stage below stays in a few hundred milliseconds. */
static bool small_joint(const mg_joint *j)
{
    if (j->nparts == 0 || j->nparts > 4)
        return false;
    size_t cuts = 0, verts = 0;
    for (size_t i = 0; i < j->nparts; i++) {
        const mg_part *p = &j->parts[i];
        mg_vec3 lo, hi;
        mg_stock_bbox(&p->stock, &lo, &hi);
        if (!(hi.x - lo.x <= 1000 && hi.y - lo.y <= 1000 && hi.z - lo.z <= 1000))
            return false;
        if (p->stock.profile)
            verts += mg_csg_vertex_count(p->stock.profile);
        cuts += p->ncuts;
        for (size_t k = 0; k < p->ncuts; k++)
            verts += mg_csg_vertex_count(p->cuts[k].profile);
    }
    return cuts <= 12 && verts <= 400;
}

/* A failure must say why. */
static void expect_reason(mg_status st, const mg_error *err)
{
    if (st != MG_OK && (err->msg[0] == '\0' || st == MG_ERR_INTERNAL))
        abort();
}

/* Each part meshed on a coarse grid; a mesh that comes out must have a finite volume. */
static void run_mesh(const mg_eval *s)
{
    mg_error err;
    mg_error_clear(&err);
    for (size_t i = 0; i < s->nparts; i++) {
        mg_mesh m;
        mg_mesh_init(&m);
        mg_mesh_opts o = {.resolution = 12, .max_cells = 24};
        mg_status st = mg_eval_part_mesh(&s->parts[i], &o, &m, NULL, &err);
        expect_reason(st, &err);
        if (st == MG_OK && m.nt > 0) {
            mg_mesh_check ck;
            mg_mesh_validate(&m, &ck);
            if (!isfinite(ck.volume))
                abort();
        }
        mg_mesh_free(&m);
    }
}

/* Millability of the milled joint, and its coupling with the design on 8 voxels. */
static void run_check(const mg_joint *j, const mg_eval *an)
{
    mg_error err;
    mg_error_clear(&err);
    mg_eval *des = NULL;
    mg_mill_report m = {0};
    mg_coupling c = {0};
    mg_status st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &des, &err);
    if (st == MG_OK)
        st = mg_millability(an, NAN, 0.01, &m, &err);
    mg_coupling_opts o = {.voxels = 8, .voxel_samples = 1, .skip_exact = true};
    if (st == MG_OK)
        st = mg_coupling_compute(an, des, &o, &c, &err);
    expect_reason(st, &err);
    if (st == MG_OK && !isfinite(c.violation))
        abort();
    mg_coupling_free(&c);
    mg_mill_report_free(&m);
    mg_eval_free(des);
}

/* One evaluation at the bit radius serves the meshes and the check. */
static void run_pipeline(const mg_joint *j, double r)
{
    mg_error err;
    mg_error_clear(&err);
    mg_eval *an = NULL;
    mg_status st = mg_eval_new(j, r, MG_CUTS_OPENED, 0, &an, &err);
    expect_reason(st, &err);
    if (st == MG_OK) {
        run_mesh(an);
        run_check(j, an);
    }
    mg_eval_free(an);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 8192)
        return 0;
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    if (mg_mxg_parse((const char *)data, size, "fuzz.mxg", NULL, 0, &j, &err) != MG_OK)
        return 0;
    if (small_joint(j)) {
        double r = j->tool_radius > 0 && j->tool_radius <= 10 ? j->tool_radius : 3.175;
        run_pipeline(j, r);
    }
    mg_joint_free(j);
    return 0;
}
