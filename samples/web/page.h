#pragma once
// The station's page (samples/web/page/), built into the binary: the HTML
// served at GET / and the script at GET /page.js. No CDN, no build step.

namespace spir::web {

extern const char* const kPageHtml;
extern const char* const kPageJs;

}  // namespace spir::web
