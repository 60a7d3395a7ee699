/* The viewer page's sources, compiled in by web/embed.cmake (private to src/view). */
#ifndef MG_VIEW_ASSETS_H
#define MG_VIEW_ASSETS_H

#include <stddef.h>

typedef struct mg_view_asset_entry {
    const char *name; /* "viewer.html", "viewer.js", "viewer.css"; NULL ends the table */
    const char *data; /* NUL-terminated */
    size_t len;
} mg_view_asset_entry;

extern const mg_view_asset_entry vw_asset_table[];

#endif
