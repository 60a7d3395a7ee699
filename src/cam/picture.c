/* cam pictures: a render of the part in a setup's orientation (machine +Z up, the tool
 * direction), with the work zero marked by a small cube and the tool direction by a
 * post standing on it, drawn by the render module. */
#include "migumi/cam.h"
#include "migumi/render.h"
#include "migumi/solid.h"
#include "migumi/vec.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Append the box [lo, hi] (outward triangles) to m, sized for it by the caller. */
static void put_box(mg_mesh *m, mg_vec3 lo, mg_vec3 hi)
{
    uint32_t b = (uint32_t)m->nv;
    for (int k = 0; k < 8; k++) {
        m->v[3 * m->nv] = k & 1 ? hi.x : lo.x;
        m->v[3 * m->nv + 1] = k & 2 ? hi.y : lo.y;
        m->v[3 * m->nv + 2] = k & 4 ? hi.z : lo.z;
        m->nv++;
    }
    static const uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                      {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (int k = 0; k < 12; k++) {
        for (int c = 0; c < 3; c++)
            m->t[3 * m->nt + c] = b + f[k][c];
        m->nt++;
    }
}

mg_status mg_cam_part_mesh(const mg_cam_job *j, size_t part, mg_mesh *out, mg_error *err)
{
    mg_mesh_opts mo = {.resolution = 64};
    mg_mesh_init(out);
    return mg_eval_part_mesh(&j->eval->parts[part], &mo, out, NULL, err);
}

mg_status mg_cam_setup_picture(const mg_cam_job *j, const mg_cam_setup *s, const mg_mesh *part_mesh, int width,
                               mg_image *out, mg_error *err)
{
    const mg_eval_part *p = &j->eval->parts[s->part];
    mg_mesh m[2];
    mg_mesh_init(&m[0]);
    mg_mesh_init(&m[1]);
    m[0].v = malloc(3 * part_mesh->nv * sizeof *m[0].v);
    m[1].v = malloc(3 * 16 * sizeof *m[1].v);
    m[1].t = malloc(3 * 24 * sizeof *m[1].t);
    mg_status st = MG_OK;
    if (!m[0].v || !m[1].v || !m[1].t) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    /* World (the state placed) -> assembled part frame -> machine frame. */
    const mg_frame *f = &s->frame;
    for (size_t i = 0; i < part_mesh->nv; i++) {
        mg_vec3 w = {part_mesh->v[3 * i], part_mesh->v[3 * i + 1], part_mesh->v[3 * i + 2]};
        mg_vec3 q = mg_v3_sub(mg_xform_apply(&p->inv, w), f->origin);
        m[0].v[3 * i] = mg_v3_dot(q, f->u);
        m[0].v[3 * i + 1] = mg_v3_dot(q, f->v);
        m[0].v[3 * i + 2] = mg_v3_dot(q, f->n);
    }
    m[0].nv = part_mesh->nv;
    m[0].t = part_mesh->t; /* borrowed */
    m[0].nt = part_mesh->nt;
    double a = 1.5, h = 0.4 * (mg_v3_len(mg_v3_sub(p->hi, p->lo)));
    put_box(&m[1], (mg_vec3){-a, -a, -a}, (mg_vec3){a, a, a});
    put_box(&m[1], (mg_vec3){-a / 3, -a / 3, a}, (mg_vec3){a / 3, a / 3, h});
    size_t colors[2] = {s->part, s->part + 3};
    mg_render_opts ro = {.view = MG_VIEW_ISO, .width = width, .height = width * 3 / 4, .supersample = 1};
    st = mg_render_meshes(m, colors, 2, &ro, out, err);
done:
    m[0].t = NULL;
    mg_mesh_free(&m[0]);
    mg_mesh_free(&m[1]);
    return st;
}
