// A look at a message's wire bytes before protobuf parses them.
//
// libprotobuf (3.21) reserves a string or bytes field's declared length, up to 50 MB
// (its kSafeStringSize), before it finds that the bytes are not there, and it does so for
// unknown fields too. So a 41-byte frame from a stranger, declaring a 45 MB string in an
// unknown field of Hello, made armlab-controller's resident peak jump from 33 to 77 MB
// (measured with scripts/hostile's junk). lengths_fit() walks the bytes as the parser would
// and refuses any length-delimited field that runs past the bytes enclosing it, at every depth
// of the message's own message fields; a message it passes allocates at most about its size.
#pragma once

#include <string_view>

namespace google::protobuf {
class Descriptor;
}

namespace armlab::proto {

// Whether every length-delimited field of `bytes`, read as a message of `type`, lies within
// the bytes that hold it (the payload, or the enclosing message field), and every tag and
// varint is whole. False also where protobuf's parser fails anyway (a truncated varint, an
// end-group without its start, nesting past 100). Fields `type` does not name are checked
// at their own level only; groups are walked to their end.
[[nodiscard]] bool lengths_fit(const google::protobuf::Descriptor& type,
                               std::string_view bytes) noexcept;

}  // namespace armlab::proto
