/* mg_evaluate_model: one method's model milled as written, against the design. */
#include "an_internal.h"

#include <math.h>
#include <string.h>

mg_status mg_evaluate_model(const mg_joint *model, const mg_eval *design, double r,
                            const mg_coupling_opts *co, bool mill, mg_model_eval *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_eval *an = NULL;
    mg_mill_report mr = {0};
    mg_coupling cp = {0};
    mg_status st = mg_eval_new(model, r, MG_CUTS_AS_WRITTEN, 0, &an, err);
    mg_eval_set_memo(an, mg_eval_memo(design)); /* the design's memo serves the model too */
    if (!st && mill)
        st = mg_millability(an, NAN, 0, &mr, err); /* each cut at its own bit (r unless it names one) */
    if (!st)
        st = mg_coupling_compute(an, design, co, &cp, err);
    if (!st) {
        out->millable = mr.millable;
        out->coupled = cp.coupled;
        out->overlap = cp.overlap;
        out->gap = cp.gap;
        out->violation = cp.violation;
        out->deviation = cp.deviation;
    }
    mg_coupling_free(&cp);
    mg_mill_report_free(&mr);
    mg_eval_free(an);
    return st;
}
