// comp — the library's version (comp/version.h, generated from the project version).
#include "comp/version.h"

namespace comp {

const char* version() { return COMP_VERSION_STRING; }

}  // namespace comp
