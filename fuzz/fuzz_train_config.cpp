// The YAML training config reader on arbitrary text: a config, or an error that
// names the file. A config it accepts is written back (toYaml) as text that reads
// to the same config.
#include <stdexcept>

#include "cbtrl/training/train_config.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cbtrl::training::TrainConfig config;
  try {
    config = cbtrl::training::parseTrainConfig(text, "fuzz.yaml");
  } catch (const std::runtime_error& e) {
    cbtrl::fuzz::requireNamed(e, "fuzz.yaml");
    return 0;
  }
  const std::string written = cbtrl::training::toYaml(config);
  try {
    const std::string again = cbtrl::training::toYaml(cbtrl::training::parseTrainConfig(written, "written.yaml"));
    if (again != written) cbtrl::fuzz::fail("a written config reads back as another:\n" + written + "\n---\n" + again);
  } catch (const std::runtime_error& e) {
    cbtrl::fuzz::fail(std::string("a written config does not read back: ") + e.what() + "\n" + written);
  }
  return 0;
}
