/* libFuzzer harness: arbitrary bytes as G-code. Every input must either parse or fail
 * with MG_ERR_INPUT and a located, non-empty message; never crash, leak or hang. What
 * parses is swept through a small dexel block, which must neither fail nor gain material.
 * The seeds in fuzz/seeds/gcode/ cut into that block (the test programs' setups put
 * their moves outside it).
 * fuzz-seeds: fuzz/seeds/gcode/*.nc tests/data/gcode/good/*.nc tests/data/gcode/bad/*.nc */
#include "migumi/gcode.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static mg_status block(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err)
{
    (void)ctx;
    (void)p0;
    (void)d;
    return mg_ivals_push(out, fmax(t0, -5.0), fmin(t1, 5.0), err);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mg_gcode *g = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_warnings w = {0};
    mg_gcode_opts o = mg_gcode_opts_default();
    o.lenient = size > 0 && (data[0] & 1);
    mg_status st = mg_gcode_parse((const char *)data, size, "fuzz.nc", &o, &g, &w, &err);
    mg_warnings_free(&w);
    if (st != MG_OK) {
        if (st == MG_ERR_INPUT && (err.msg[0] == '\0' || err.line <= 0 || err.col <= 0))
            abort();
        return 0;
    }
    if (g->nmoves <= 64) {
        mg_sim_opts so = mg_sim_opts_default();
        so.resolution = 1.0;
        so.tool_radius = 1.5;
        mg_sim *s = NULL;
        if (mg_sim_new((mg_vec3){-5, -5, -5}, (mg_vec3){5, 5, 5}, &so, block, NULL, &s, &err) != MG_OK)
            abort();
        double v0 = mg_sim_volume(s);
        mg_sim_report rep;
        memset(&rep, 0, sizeof rep);
        if (mg_sim_run(s, g, &g->setup, &rep, &err) != MG_OK)
            abort();
        double v1 = mg_sim_volume(s);
        if (!(v1 <= v0 + 1e-6) || !(v1 >= -1e-6))
            abort();
        mg_sim_free(s);
    }
    mg_gcode_free(g);
    return 0;
}
