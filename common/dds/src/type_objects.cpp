// The TypeObjects that fastddsgen -typeobject generates for kairos.idl, put
// into Fast DDS's type factory. In a translation unit of its own: Fast DDS's
// dynamic-types headers declare operator== overloads that make Eigen's
// ambiguous, so they must not meet Eigen in one file. Built without them
// (-DKAIROS_TYPE_OBJECTS=OFF, the clang builds), this does nothing and the
// endpoints announce their type names only.
#if KAIROS_TYPE_OBJECTS
#include "kairosTypeObject.h"
#endif

namespace kairos::dds {

void register_type_objects() {
#if KAIROS_TYPE_OBJECTS
  registerkairosTypes();
#endif
}

}  // namespace kairos::dds
