/* libFuzzer harness: arbitrary bytes as .mxg text. Every input must either parse or fail
 * with MG_ERR_INPUT and a located, non-empty message; never crash, leak or hang. What
 * parses must be written (the writer refuses nothing the reader accepted) and read back
 * as an equal model.
 * fuzz-seeds: joints/*.mxg tests/examples/*.mxg tests/bad/*.mxg tests/data/reliability/*.mxg */
#include "migumi/mxg.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_mxg_parse((const char *)data, size, "fuzz.mxg", NULL, 0, &j, &err);
    if (st == MG_OK) {
        /* What parses must write and parse back. */
        mg_buf b = {0};
        if (mg_mxg_write(j, &b, &err) != MG_OK)
            abort();
        mg_joint *k = NULL;
        if (mg_mxg_parse(b.data, b.len, "written.mxg", NULL, 0, &k, &err) != MG_OK)
            abort();
        char why[256];
        if (!mg_joint_equal(j, k, 1e-9, why, sizeof why))
            abort();
        mg_joint_free(k);
        mg_buf_free(&b);
        mg_joint_free(j);
    } else if (st == MG_ERR_INPUT && (err.msg[0] == '\0' || err.line <= 0)) {
        abort();
    }
    return 0;
}
