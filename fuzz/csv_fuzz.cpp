// libFuzzer target: the CSV reader (common/csv.h) and what `biax link` and `biax evaluate` do with
// the table it returns: every cell converted as a number and an integer, link_table (the link
// command's whole path), evaluate_tracking with the table as both tracked and truth.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "biax/common/csv.h"
#include "biax/synthetic/evaluate.h"
#include "biax/tracking/feature_io.h"
#include "fuzz_util.h"


extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  biax::CsvTable table;
  bool parsed = false;
  biax::fuzz::expect_biax_errors_only("parse_csv", [&] {
    table = biax::parse_csv(text, "fuzz.csv");
    parsed = true;
  });
  if (!parsed) return 0;
  for (std::size_t r = 0; r < table.size(); ++r)
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      biax::fuzz::expect_biax_errors_only("CsvTable::number", [&] { (void)table.number(r, c); });
      biax::fuzz::expect_biax_errors_only("CsvTable::integer", [&] { (void)table.integer(r, c); });
    }
  for (const char* name : {"frame", "x", "y", "r", "particle"})
    biax::fuzz::expect_biax_errors_only("CsvTable::numbers", [&] { (void)table.numbers(name); });
  biax::fuzz::expect_biax_errors_only("link_table", [&] {
    biax::tracking::LinkOptions options;
    options.search_range_px = 8;
    options.memory = 2;
    biax::tracking::LinkSummary summary;
    (void)biax::tracking::link_table(table, options, &summary);
  });
  biax::fuzz::expect_biax_errors_only("evaluate_tracking", [&] {
    (void)biax::synthetic::evaluate_tracking(table, table);
  });
  return 0;
}
