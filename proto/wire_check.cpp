#include "armlab/proto/wire_check.hpp"

#include <google/protobuf/descriptor.h>

#include <cstdint>

namespace armlab::proto {

namespace {

constexpr int kMaxDepth = 100;  // protobuf's default recursion limit

// A cursor over wire bytes.
struct Wire {
  const unsigned char* p;
  const unsigned char* end;

  bool varint(std::uint64_t& v) noexcept {
    v = 0;
    for (int shift = 0; shift < 64 && p < end; shift += 7) {
      const unsigned char b = *p++;
      v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if ((b & 0x80) == 0) return true;
    }
    return false;
  }
  bool skip(std::uint64_t n) noexcept {
    if (n > static_cast<std::uint64_t>(end - p)) return false;
    p += n;
    return true;
  }
};

bool fields_fit(const google::protobuf::Descriptor* type, Wire& w, int depth,
                std::uint64_t group) noexcept;

// One field's value, its tag read; `type` names the enclosing message (nullptr: unknown).
bool value_fits(const google::protobuf::Descriptor* type, std::uint64_t tag, Wire& w,
                int depth) noexcept {
  const std::uint64_t number = tag >> 3;
  std::uint64_t v = 0;
  switch (tag & 7) {
    case 0:
      return w.varint(v);
    case 1:
      return w.skip(8);
    case 5:
      return w.skip(4);
    case 2: {
      if (!w.varint(v) || v > static_cast<std::uint64_t>(w.end - w.p)) return false;
      const google::protobuf::FieldDescriptor* f =
          type != nullptr && number <= 0x1FFFFFFF
              ? type->FindFieldByNumber(static_cast<int>(number))
              : nullptr;
      if (f != nullptr && f->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE) {
        if (depth + 1 > kMaxDepth) return false;
        Wire inner{w.p, w.p + v};
        if (!fields_fit(f->message_type(), inner, depth + 1, 0)) return false;
      }
      w.p += v;
      return true;
    }
    case 3:  // a group, unknown here: its fields, to its end-group of the same number
      return depth + 1 <= kMaxDepth && fields_fit(nullptr, w, depth + 1, number);
    default:
      return false;  // an end-group outside its group, or wire types 6 and 7
  }
}

// The fields up to the end of `w`, or up to the end-group of field `group` (0: none).
bool fields_fit(const google::protobuf::Descriptor* type, Wire& w, int depth,
                std::uint64_t group) noexcept {
  while (w.p < w.end) {
    std::uint64_t tag = 0;
    if (!w.varint(tag) || (tag >> 3) == 0) return false;
    if ((tag & 7) == 4) return group != 0 && (tag >> 3) == group;
    if (!value_fits(type, tag, w, depth)) return false;
  }
  return group == 0;
}

}  // namespace

bool lengths_fit(const google::protobuf::Descriptor& type, std::string_view bytes) noexcept {
  const auto* begin = reinterpret_cast<const unsigned char*>(bytes.data());
  Wire w{begin, begin + bytes.size()};
  return fields_fit(&type, w, 0, 0);
}

}  // namespace armlab::proto
