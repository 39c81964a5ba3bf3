// report_sample: writes the HTML report of a stored run, for the browser test
// (run_report_browser.sh) until `vorex export --html` exists.
//
//   report_sample DB RUN OUT.html [MORE_RUN ...]
//
// The episodes of every MORE_RUN are appended to RUN's (renumbered after them), which makes a
// run with several strategies out of `vorex sim --db` runs of one strategy each. Exit 0 on
// success; 2 with one line on stderr for bad arguments, an unknown run or a file it cannot
// read or write.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "storage/run_store.h"
#include "web_export/html_report.h"

namespace {

vorex::RunId ParseRun(const char* text) {
  char* end = nullptr;
  const long long v = std::strtoll(text, &end, 10);
  if (end == text || *end != '\0' || v <= 0) {
    throw std::invalid_argument(std::string("bad run id '") + text + "'");
  }
  return vorex::RunId{v};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: report_sample DB RUN OUT.html [MORE_RUN ...]\n");
    return 2;
  }
  try {
    vorex::RunStoreOptions options;
    options.read_only = true;
    vorex::RunStore store(argv[1], options);
    vorex::ReportInput input = vorex::LoadReportInput(store, ParseRun(argv[2]));
    for (int k = 4; k < argc; ++k) {
      vorex::ReportInput more = vorex::LoadReportInput(store, ParseRun(argv[k]));
      for (vorex::ReportEpisode& e : more.episodes) {
        e.index = static_cast<int>(input.episodes.size());
        input.episodes.push_back(std::move(e));
      }
    }
    vorex::WriteHtmlReport(input, argv[3]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "report_sample: %s\n", e.what());
    return 2;
  }
  return 0;
}
