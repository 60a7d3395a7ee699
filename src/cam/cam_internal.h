/* Private to src/cam/. */
#ifndef MG_CAM_INTERNAL_H
#define MG_CAM_INTERNAL_H

#include "migumi/cam.h"

/* Append s (may be NULL) with <, > and & escaped, for SVG and HTML text. */
void cam_xml_escape(mg_buf *out, const char *s);

#endif
