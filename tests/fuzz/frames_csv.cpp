// frames.csv as spir::log reads it (readFramesCsv). Properties: a refusal is
// std::runtime_error naming the file; every accepted row has one field per
// header column; the rows written back (columns in name order) read back to
// the same rows.
#include "fuzz_support.h"

#include <spir/log/frames_csv.h>

#include <fstream>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = spir::fuzz::scratchDir() / "frames.csv";
  spir::fuzz::writeFile(file, std::span<const std::uint8_t>(data, size));
  std::vector<spir::FramesCsvRecord> rows;
  try {
    rows = spir::readFramesCsv(file);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find("frames.csv") == std::string::npos) {
      spir::fuzz::fail(std::string("an error that does not name the file: ") + e.what());
    }
    return 0;
  }
  if (rows.empty()) return 0;
  const std::size_t columns = rows.front().size();
  for (const spir::FramesCsvRecord& row : rows) {
    if (row.size() != columns) spir::fuzz::fail("rows of different widths were accepted");
  }
  const std::filesystem::path again = spir::fuzz::scratchDir() / "again.csv";
  {
    std::ofstream out(again, std::ios::binary);
    bool first = true;
    for (const auto& [name, value] : rows.front()) {
      out << (first ? "" : ",") << name;
      first = false;
    }
    out << '\n';
    for (const spir::FramesCsvRecord& row : rows) {
      first = true;
      for (const auto& [name, value] : row) {
        out << (first ? "" : ",") << value;
        first = false;
      }
      out << '\n';
    }
  }
  if (spir::readFramesCsv(again) != rows) spir::fuzz::fail("frames.csv changed on a round trip");
  return 0;
}
