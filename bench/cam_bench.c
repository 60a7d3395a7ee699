/* Benchmark of `migumi cam`: cam_bench [--tool T] FILE.mxg... For each joint: load,
 * evaluate, plan every setup and toolpath and produce every program, the setup sheets
 * and the DXF/SVG texts in memory (no disk); wall time per joint, setups, cuts, moves
 * and G-code bytes, or the refusal. --tool T: a preset name. */
#include "migumi/cam.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Everything mg_cam_write_dir writes, built in memory; returns the G-code bytes. */
static size_t all_texts(const mg_cam_job *job, size_t *moves, mg_error *err, mg_status *st)
{
    size_t bytes = 0;
    *moves = 0;
    *st = MG_OK;
    for (size_t i = 0; *st == MG_OK && i < job->nsetups; i++) {
        const mg_cam_setup *s = &job->setups[i];
        mg_buf b = {0};
        *st = mg_cam_setup_program(job, s, &b, err);
        bytes += b.len;
        *moves += s->path.n;
        mg_buf_free(&b);
        for (size_t c = 0; c < s->ncuts; c++) {
            mg_cam_layer ly[2] = {{"PROFILE", &s->cuts[c].removed, "#000", 7},
                                  {"MILLPATH", &s->cuts[c].centres, "#06c", 5}};
            mg_cam_dxf(ly, 2, &b);
            mg_cam_svg(ly, 2, NULL, &b);
            mg_buf_free(&b);
        }
    }
    mg_buf b = {0};
    mg_cam_sheet_md(job, &b);
    mg_cam_sheet_html(job, &b);
    mg_buf_free(&b);
    return bytes;
}

int main(int argc, char **argv)
{
    const char *preset = NULL;
    int first = 1;
    if (argc > 2 && !strcmp(argv[1], "--tool")) {
        preset = argv[2];
        first = 3;
    }
    if (first >= argc) {
        fprintf(stderr, "usage: cam_bench [--tool PRESET] FILE.mxg...\n");
        return 2;
    }
    printf("| joint | parts | setups | cuts | moves | G-code bytes | time (ms) | result |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|---|\n");
    double worst = 0, total = 0;
    int fails = 0;
    for (int a = first; a < argc; a++) {
        const char *base = strrchr(argv[a], '/');
        base = base ? base + 1 : argv[a];
        mg_error err;
        mg_error_clear(&err);
        mg_cam_opts o = mg_cam_opts_default();
        mg_joint *j = NULL;
        mg_eval *e = NULL;
        mg_cam_job job = {0};
        double t0 = now_s();
        mg_status st = mg_mxg_load(argv[a], NULL, 0, &j, &err);
        if (st == MG_OK && preset)
            st = mg_cam_tool_preset(preset, &o.tool, &err);
        if (st == MG_OK)
            st = mg_eval_new(j, NAN, MG_CUTS_AS_WRITTEN, 0, &e, &err);
        if (st == MG_OK)
            st = mg_cam_build(e, &o, NULL, NULL, &job, &err);
        size_t moves = 0, bytes = 0, cuts = 0;
        if (st == MG_OK)
            bytes = all_texts(&job, &moves, &err, &st);
        double ms = 1e3 * (now_s() - t0);
        for (size_t i = 0; i < job.nsetups; i++)
            cuts += job.setups[i].ncuts;
        char msg[1100];
        if (st == MG_OK)
            snprintf(msg, sizeof msg, "ok");
        else
            snprintf(msg, sizeof msg, "refused: %s", err.msg);
        printf("| %s | %zu | %zu | %zu | %zu | %zu | %.1f | %s |\n", base, j ? j->nparts : 0, job.nsetups, cuts, moves,
               bytes, ms, msg);
        fails += st != MG_OK;
        worst = fmax(worst, ms);
        total += ms;
        mg_cam_job_free(&job);
        mg_eval_free(e);
        mg_joint_free(j);
    }
    printf("\n%d joints, %d refused; worst %.1f ms, total %.1f ms\n", argc - first, fails, worst, total);
    return 0;
}
