// The TypeObjects that fastddsgen -typeobject generates for kairos.idl, put
// into Fast DDS's type factory. In a translation unit of its own: Fast DDS's
// dynamic-types headers declare operator== overloads that make Eigen's
// ambiguous, so they must not meet Eigen in one file.
#include "kairosTypeObject.h"

namespace kairos::dds {

void register_type_objects() { registerkairosTypes(); }

}  // namespace kairos::dds
