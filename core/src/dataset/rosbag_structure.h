// The container of a ROS 1 bag (format 2.0), checked record by record before librosbag reads
// it. librosbag trusts the lengths and offsets it reads: a damaged record header makes it
// allocate what the header says (gigabytes from one flipped bit), an index offset past its
// chunk makes it read outside the chunk's buffer, and a chunk-info count loops over the rest of
// the file. checkBagStructure walks every record with each length checked against the bytes
// that hold it, decompresses each chunk (bz2 streamed, so only the bytes really there are
// allocated; lz4 bounded by its ratio) and walks the records inside, and checks that the index
// points only at message records inside the chunk it names. What it accepts, librosbag reads
// within bounds. docs/log-format.md, "ROS 1 bags".
#pragma once

#include <cstdint>
#include <string>

namespace monoscope::detail::ros1 {

// Limits on sizes read from a bag, checked before anything is allocated from them.
constexpr std::uint32_t kMaxRecordHeaderBytes = 1u << 20;  // one record's header fields
constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;       // one chunk, decompressed

struct BagStructure {
  std::uint32_t connections = 0, chunks = 0;
  std::uint64_t messages = 0;     // index entries
  std::uint64_t chunk_bytes = 0;  // decompressed, summed over the chunks
};

// Throws monoscope::Error naming `path`, the byte offset of the record, the field and what was
// expected, for the first record that is not a well-formed part of an indexed 2.0 bag.
BagStructure checkBagStructure(const std::string& path);

}  // namespace monoscope::detail::ros1
