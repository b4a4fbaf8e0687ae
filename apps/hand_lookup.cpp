// --hand FILE.yaml or a hand's name: the library's lookup (hand/hand_lookup.h),
// which the Python module's hand= shares.
#include "commands.h"

#include <graspability/hand/hand_lookup.h>
#include <graspability/hand/hand_model.h>

#include <string>

namespace graspability::cli {

HandModel loadHandArgument(const std::string& arg) { return loadHandByNameOrFile(arg); }

}  // namespace graspability::cli
