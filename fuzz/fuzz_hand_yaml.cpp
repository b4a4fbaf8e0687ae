// libFuzzer target: the hand-file parser, HandModel::fromYamlString().
// Contract (hand_model.h): any text either gives a valid hand or throws
// std::runtime_error; anything else (another exception, a crash, a hang, UB)
// is a bug. A parsed hand must survive a YAML round trip unchanged, and a hand
// small enough for a 2 mm template is rasterised at two states to exercise
// the template bank on whatever polygons the parser accepted.
#include <graspability/hand/hand_model.h>
#include <graspability/templates/template_bank.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace gr = graspability;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const gr::HandModel hand = gr::HandModel::fromYamlString(text, "fuzz.yaml");
    const gr::HandModel again = gr::HandModel::fromYamlString(hand.toYamlString(), "round trip");
    if (again != hand) gr::fuzz::violated("toYamlString() does not read back to the same hand");
    const double radius = hand.maxRadius_m();
    if (!(std::isfinite(radius) && radius > 0)) gr::fuzz::violated("maxRadius_m() is not positive");
    if (radius <= 0.2) {  // at most ~100 px radius at 2 mm: cheap to render
      const gr::TemplateBank bank(hand, 0.002);
      for (const double d : {hand.openingMin_m(), hand.openingMax_m()}) {
        const gr::TemplatePair t = bank.render(gr::HandState{d, 0.3});
        if (t.contact.rows != bank.size_px() || t.collision.cols != bank.size_px())
          gr::fuzz::violated("template size differs from size_px()");
      }
    }
  } catch (const std::runtime_error&) {
    // Documented outcome for a bad hand file.
  }
  return 0;
}
