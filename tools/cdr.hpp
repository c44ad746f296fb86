#pragma once
// A Kairos message to and from the bytes Fast DDS puts on the wire for it
// (XCDR1 with its encapsulation header): what a recording stores, so that a
// replay writes exactly what was received.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <stdexcept>
#include <vector>

namespace kairos::tools {

template <class T, class PubSubType>
void to_cdr(const T& m, std::vector<unsigned char>& out) {
  static PubSubType type;
  auto* data = const_cast<T*>(&m);  // Fast DDS's serializer takes void*; it does not write
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
  if (!type.serialize(data, &payload)) throw std::runtime_error("cannot serialize a " + std::string(type.getName()));
  out.assign(payload.data, payload.data + payload.length);
}

/// False when `cdr` is not a well-formed sample of T.
template <class T, class PubSubType>
bool from_cdr(const std::vector<unsigned char>& cdr, T& m) {
  static PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(cdr.size()));
  if (!cdr.empty()) std::memcpy(payload.data, cdr.data(), cdr.size());
  payload.length = static_cast<uint32_t>(cdr.size());
  try {
    return type.deserialize(&payload, &m);
  } catch (const std::exception&) {  // fastcdr throws on a short buffer
    return false;
  }
}

}  // namespace kairos::tools
