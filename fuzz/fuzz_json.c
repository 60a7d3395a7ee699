/* libFuzzer harness: arbitrary bytes as a MiGumi editor project. Every input must either
 * import or fail with a located message; an imported joint must export, and what it
 * exports must import again (and write as .mxg).
 * fuzz-seeds: tests/data/reference-projects/*.json */
#include "migumi/mxg.h"

#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_warnings w = {0};
    mg_status st = mg_json_import((const char *)data, size, "fuzz.json", NULL, &j, &w, &err);
    mg_warnings_free(&w);
    if (st == MG_OK) {
        mg_buf b = {0}, t = {0};
        if (mg_json_export(j, NULL, &b, &err) != MG_OK || mg_mxg_write(j, &t, &err) != MG_OK)
            abort();
        mg_joint *k = NULL;
        if (mg_json_import(b.data, b.len, "exported.json", NULL, &k, NULL, &err) != MG_OK)
            abort();
        mg_joint_free(k);
        mg_buf_free(&b);
        mg_buf_free(&t);
        mg_joint_free(j);
    } else if (err.msg[0] == '\0' || (err.line > 0 && err.col <= 0)) {
        abort();
    }
    return 0;
}
