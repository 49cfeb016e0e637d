#include "dataset/rosbag_structure.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "monoscope/error.h"

namespace monoscope::detail::ros1 {

namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::size_t kMagicBytes = sizeof kMagic - 1;
// Record kinds (the "op" field) of format 2.0.
constexpr std::uint8_t kOpMessage = 0x02, kOpBagHeader = 0x03, kOpIndex = 0x04, kOpChunk = 0x05,
                       kOpChunkInfo = 0x06, kOpConnection = 0x07;
// LZ4 cannot expand its input by more than 255 times (one length byte per 255 output bytes);
// the frame's headers add a little.
constexpr std::uint64_t kMaxLz4Ratio = 256;

std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
std::uint64_t le64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(le32(p)) | static_cast<std::uint64_t>(le32(p + 4)) << 32;
}

// Bytes to walk: the file, or one decompressed chunk in memory.
class Bytes {
 public:
  virtual ~Bytes() = default;
  virtual std::uint64_t size() const = 0;
  virtual void read(std::uint64_t pos, std::size_t n, std::uint8_t* out) const = 0;
};

class FileBytes final : public Bytes {
 public:
  FileBytes(std::ifstream& in, std::uint64_t base, std::uint64_t size)
      : in_(in), base_(base), size_(size) {}
  std::uint64_t size() const override { return size_; }
  void read(std::uint64_t pos, std::size_t n, std::uint8_t* out) const override {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(base_ + pos));
    in_.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in_ || static_cast<std::size_t>(in_.gcount()) != n)
      throw Error("cannot read " + std::to_string(n) + " bytes at byte " +
                  std::to_string(base_ + pos));
  }

 private:
  std::ifstream& in_;
  std::uint64_t base_, size_;
};

class MemoryBytes final : public Bytes {
 public:
  explicit MemoryBytes(const std::vector<std::uint8_t>& b) : b_(b) {}
  std::uint64_t size() const override { return b_.size(); }
  void read(std::uint64_t pos, std::size_t n, std::uint8_t* out) const override {
    std::memcpy(out, b_.data() + pos, n);  // callers check pos + n <= size()
  }

 private:
  const std::vector<std::uint8_t>& b_;
};

using Fields = std::map<std::string, std::string>;

struct Record {
  std::uint64_t pos = 0;  // of its header length, in the bytes walked
  Fields fields;
  std::uint8_t op = 0;
  std::uint64_t data_pos = 0;
  std::uint32_t data_len = 0;
  std::uint64_t end() const { return data_pos + data_len; }
};

// A header block: fields of `<len><name>=<value>` that must fill it exactly, as ros::Header's
// parser wants (it reads a field's bytes before it checks them against the block).
bool parseFields(const std::uint8_t* p, std::size_t n, Fields* f, std::string* why) {
  std::size_t i = 0;
  while (i < n) {
    if (n - i < 4) {
      *why = "the last field's length is cut short (" + std::to_string(n - i) + " bytes)";
      return false;
    }
    const std::uint32_t len = le32(p + i);
    i += 4;
    if (len > n - i) {
      *why = "a field length of " + std::to_string(len) + " bytes runs past the header (" +
             std::to_string(n - i) + " left)";
      return false;
    }
    const char* s = reinterpret_cast<const char*>(p + i);
    const char* eq = static_cast<const char*>(std::memchr(s, '=', len));
    if (!eq) {
      *why = "a field without '='";
      return false;
    }
    (*f)[std::string(s, eq)] = std::string(eq + 1, s + len);
    i += len;
  }
  return true;
}

class Walker {
 public:
  Walker(std::string path, std::uint64_t file_size) : path_(std::move(path)), file_size_(file_size) {}

  [[noreturn]] void fail(std::uint64_t at, const std::string& what) const {
    throw Error(path_ + ": byte " + std::to_string(at) + ": " + what +
                " (a damaged or truncated ROS 1 bag)");
  }

  // The record at `pos` of `b` (the file, or chunk `chunk_at`'s bytes: `where` says which),
  // every length checked against `b`'s size.
  Record record(const Bytes& b, std::uint64_t pos, std::uint64_t report_at,
                const std::string& where) const {
    Record r;
    r.pos = pos;
    std::uint8_t u[4];
    if (b.size() - pos < 4)
      fail(report_at, "a record starts here, but " + where + " ends " +
                          std::to_string(b.size() - pos) + " bytes later");
    b.read(pos, 4, u);
    const std::uint32_t header_len = le32(u);
    if (header_len > kMaxRecordHeaderBytes)
      fail(report_at, "a record header of " + std::to_string(header_len) +
                          " bytes (at most " + std::to_string(kMaxRecordHeaderBytes) + ")");
    if (b.size() - pos - 4 < static_cast<std::uint64_t>(header_len) + 4)
      fail(report_at, "a record header of " + std::to_string(header_len) + " bytes runs past the end of " + where);
    std::vector<std::uint8_t> h(header_len);
    b.read(pos + 4, header_len, h.data());
    std::string why;
    if (!parseFields(h.data(), h.size(), &r.fields, &why)) fail(report_at, "record header: " + why);
    b.read(pos + 4 + header_len, 4, u);
    r.data_len = le32(u);
    r.data_pos = pos + 8 + header_len;
    if (b.size() - r.data_pos < r.data_len)
      fail(report_at, "record data of " + std::to_string(r.data_len) +
                          " bytes runs past the end of " + where + " (" +
                          std::to_string(b.size() - r.data_pos) + " bytes left)");
    r.op = static_cast<std::uint8_t>(u8(r, "op", report_at));
    return r;
  }

  const std::string& field(const Record& r, const char* name, std::size_t bytes,
                           std::uint64_t at) const {
    auto it = r.fields.find(name);
    if (it == r.fields.end()) fail(at, std::string("the record has no '") + name + "' field");
    if (bytes && it->second.size() != bytes)
      fail(at, std::string("field '") + name + "' is " + std::to_string(it->second.size()) +
                   " bytes, not " + std::to_string(bytes));
    if (!bytes && it->second.empty()) fail(at, std::string("field '") + name + "' is empty");
    return it->second;
  }
  std::uint32_t u8(const Record& r, const char* name, std::uint64_t at) const {
    return static_cast<std::uint8_t>(field(r, name, 1, at)[0]);
  }
  std::uint32_t u32(const Record& r, const char* name, std::uint64_t at) const {
    return le32(reinterpret_cast<const std::uint8_t*>(field(r, name, 4, at).data()));
  }
  std::uint64_t u64(const Record& r, const char* name, std::uint64_t at) const {
    return le64(reinterpret_cast<const std::uint8_t*>(field(r, name, 8, at).data()));
  }

  const std::string& path() const { return path_; }
  std::uint64_t fileSize() const { return file_size_; }

 private:
  std::string path_;
  std::uint64_t file_size_;
};

// What the walk learns of one chunk.
struct Chunk {
  std::uint64_t size = 0;                     // decompressed
  std::set<std::uint32_t> messages;           // offsets of its message records
  std::vector<std::uint32_t> index_conns;     // the index records after it, in order
  bool named = false;                         // by a chunk-info record
};

std::vector<std::uint8_t> readData(std::ifstream& in, const Walker& w, const Record& r) {
  std::vector<std::uint8_t> d(r.data_len);
  FileBytes(in, 0, w.fileSize()).read(r.data_pos, d.size(), d.data());
  return d;
}

// A bz2 chunk, streamed into memory as it decompresses: only the bytes really there are
// allocated, and decompressing to more or fewer than `size` bytes is an error.
std::vector<std::uint8_t> bunzip(const std::vector<std::uint8_t>& in, std::uint64_t size,
                                 const Walker& w, std::uint64_t at) {
  bz_stream s{};
  if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) w.fail(at, "cannot start bz2 decompression");
  std::unique_ptr<bz_stream, int (*)(bz_stream*)> end(&s, BZ2_bzDecompressEnd);
  std::vector<std::uint8_t> out;
  s.next_in = reinterpret_cast<char*>(const_cast<std::uint8_t*>(in.data()));
  s.avail_in = static_cast<unsigned>(in.size());
  for (;;) {
    const std::size_t have = out.size();
    const std::uint64_t room = std::min<std::uint64_t>(1u << 20, size + 1 - have);
    if (room == 0) break;
    out.resize(have + room);
    s.next_out = reinterpret_cast<char*>(out.data() + have);
    s.avail_out = static_cast<unsigned>(room);
    const unsigned in_before = s.avail_in;
    const int rc = BZ2_bzDecompress(&s);
    out.resize(have + room - s.avail_out);
    if (rc == BZ_STREAM_END) break;
    if (rc != BZ_OK) w.fail(at, "the chunk's bz2 data is damaged (bzlib error " + std::to_string(rc) + ")");
    if (s.avail_in == 0 && s.avail_out > 0) w.fail(at, "the chunk's bz2 data ends before its stream does");
    if (s.avail_in == in_before && out.size() == have) w.fail(at, "the chunk's bz2 data does not decompress");
  }
  if (out.size() != size)
    w.fail(at, "the chunk decompresses to " + std::string(out.size() > size ? "more than " : "") +
                   std::to_string(out.size()) + " bytes, but its 'size' field says " + std::to_string(size));
  return out;
}

std::vector<std::uint8_t> unlz4(std::vector<std::uint8_t>& in, std::uint64_t size, const Walker& w,
                                std::uint64_t at) {
  if (size > kMaxLz4Ratio * in.size() + 4096)
    w.fail(at, "the chunk's 'size' field (" + std::to_string(size) + " bytes) is more than lz4 can make of its " +
                   std::to_string(in.size()) + " compressed bytes");
  std::vector<std::uint8_t> out(size);
  unsigned int n = static_cast<unsigned int>(size);
  const int rc = roslz4_buffToBuffDecompress(reinterpret_cast<char*>(in.data()),
                                             static_cast<unsigned int>(in.size()),
                                             reinterpret_cast<char*>(out.data()), &n);
  if (rc != ROSLZ4_OK) w.fail(at, "the chunk's lz4 data is damaged (roslz4 error " + std::to_string(rc) + ")");
  if (n != size)
    w.fail(at, "the chunk decompresses to " + std::to_string(n) + " bytes, but its 'size' field says " +
                   std::to_string(size));
  return out;
}

// The records inside one chunk: connections and messages, each inside the chunk.
void walkChunk(const Walker& w, const Bytes& b, std::uint64_t chunk_at, Chunk* c) {
  for (std::uint64_t pos = 0; pos < b.size();) {
    const Record r = w.record(b, pos, chunk_at,
                              "the chunk (a record at offset " + std::to_string(pos) + " of its " +
                                  std::to_string(b.size()) + " bytes)");
    if (r.op == kOpMessage) {
      w.u32(r, "conn", chunk_at);
      w.u64(r, "time", chunk_at);
      c->messages.insert(static_cast<std::uint32_t>(pos));
    } else if (r.op == kOpConnection) {
      w.u32(r, "conn", chunk_at);
      w.field(r, "topic", 0, chunk_at);
    } else {
      w.fail(chunk_at, "a record of op " + std::to_string(r.op) + " at offset " + std::to_string(pos) +
                           " inside the chunk (a chunk holds connection and message records)");
    }
    pos = r.end();
  }
}

}  // namespace

BagStructure checkBagStructure(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the file");
  in.seekg(0, std::ios::end);
  const std::uint64_t file_size = static_cast<std::uint64_t>(in.tellg());
  Walker w(path, file_size);
  FileBytes file(in, 0, file_size);
  char head[kMagicBytes] = {};
  in.seekg(0);
  in.read(head, kMagicBytes);
  if (in.gcount() != static_cast<std::streamsize>(kMagicBytes) || std::memcmp(head, kMagic, kMagicBytes) != 0)
    throw Error(path + ": line 1: not '#ROSBAG V2.0' (only ROS 1 bags of format 2.0 are read)");
  const std::string where_file = "the file (" + std::to_string(file_size) + " bytes)";

  BagStructure out;
  // The bag header: where the index starts, and how many records it holds.
  const Record head_rec = w.record(file, kMagicBytes, kMagicBytes, where_file);
  if (head_rec.op != kOpBagHeader)
    w.fail(kMagicBytes, "the first record is of op " + std::to_string(head_rec.op) + ", not the bag header (op 3)");
  const std::uint64_t index_pos = w.u64(head_rec, "index_pos", kMagicBytes);
  out.connections = w.u32(head_rec, "conn_count", kMagicBytes);
  out.chunks = w.u32(head_rec, "chunk_count", kMagicBytes);
  // ROS 1.15 can encrypt a bag's chunks; librosbag then loads the plugin the header names.
  if (auto e = head_rec.fields.find("encryptor");
      e != head_rec.fields.end() && !e->second.empty() && e->second != "rosbag/NoEncryptor")
    throw Error(path + ": byte " + std::to_string(kMagicBytes) + ": the bag is encrypted (encryptor '" +
                e->second + "'); encrypted bags are not read: decrypt it with `rosbag decrypt` first");
  if (index_pos == 0)
    w.fail(kMagicBytes, "the bag has no index (its recording was cut short; `rosbag reindex` writes one)");
  if (index_pos < head_rec.end() || index_pos > file_size)
    w.fail(kMagicBytes, "field 'index_pos' is " + std::to_string(index_pos) + ", outside the records (" +
                            std::to_string(head_rec.end()) + " to " + std::to_string(file_size) + ")");

  // Chunks, each followed by its index records, up to index_pos.
  std::map<std::uint64_t, Chunk> chunks;
  Chunk* current = nullptr;
  std::uint64_t current_at = 0;
  std::uint64_t pos = head_rec.end();
  while (pos < index_pos) {
    const Record r = w.record(file, pos, pos, where_file);
    if (r.end() > index_pos)
      w.fail(pos, "the record runs past the index, which starts at byte " + std::to_string(index_pos));
    if (r.op == kOpChunk) {
      const std::string& compression = w.field(r, "compression", 0, pos);
      const std::uint64_t size = w.u32(r, "size", pos);
      if (size > kMaxChunkBytes)
        w.fail(pos, "a chunk of " + std::to_string(size) + " bytes (at most " + std::to_string(kMaxChunkBytes) + ")");
      Chunk& c = chunks[pos];
      c.size = size;
      if (compression == "none") {
        if (size != r.data_len)
          w.fail(pos, "an uncompressed chunk whose 'size' field (" + std::to_string(size) +
                          ") is not its data length (" + std::to_string(r.data_len) + ")");
        walkChunk(w, FileBytes(in, r.data_pos, r.data_len), pos, &c);
      } else if (compression == "bz2" || compression == "lz4") {
        if (r.data_len > kMaxChunkBytes)
          w.fail(pos, "a compressed chunk of " + std::to_string(r.data_len) + " bytes (at most " +
                          std::to_string(kMaxChunkBytes) + ")");
        std::vector<std::uint8_t> z = readData(in, w, r);
        const std::vector<std::uint8_t> d = compression == "bz2" ? bunzip(z, size, w, pos) : unlz4(z, size, w, pos);
        z = {};
        walkChunk(w, MemoryBytes(d), pos, &c);
      } else {
        w.fail(pos, "field 'compression' is '" + compression + "' (expected none, bz2 or lz4)");
      }
      out.chunk_bytes += size;
      current = &c;
      current_at = pos;
    } else if (r.op == kOpIndex) {
      if (!current) w.fail(pos, "an index record before the first chunk");
      const std::uint32_t ver = w.u32(r, "ver", pos);
      if (ver != 1) w.fail(pos, "field 'ver' of the index record is " + std::to_string(ver) + ", not 1");
      const std::uint32_t conn = w.u32(r, "conn", pos);
      const std::uint32_t count = w.u32(r, "count", pos);
      if (static_cast<std::uint64_t>(count) * 12 != r.data_len)
        w.fail(pos, "an index record of " + std::to_string(count) + " entries holds " +
                        std::to_string(r.data_len) + " bytes, not " + std::to_string(12ull * count));
      const std::vector<std::uint8_t> d = readData(in, w, r);
      for (std::uint32_t i = 0; i < count; ++i) {
        const std::uint8_t* e = d.data() + 12 * static_cast<std::size_t>(i);
        const std::uint32_t nsec = le32(e + 4), offset = le32(e + 8);
        if (nsec >= 1000000000u)
          w.fail(pos, "index entry " + std::to_string(i) + " has " + std::to_string(nsec) + " nanoseconds (at most 999999999)");
        if (!current->messages.count(offset))
          w.fail(pos, "index entry " + std::to_string(i) + " points at offset " + std::to_string(offset) +
                          " of the chunk at byte " + std::to_string(current_at) + ", where no message record starts");
      }
      current->index_conns.push_back(conn);
      out.messages += count;
    } else {
      w.fail(pos, "a record of op " + std::to_string(r.op) + " where a chunk (op 5) or an index record (op 4) belongs");
    }
    pos = r.end();
  }

  // The index: the connections, then one chunk-info record per chunk.
  std::set<std::uint32_t> conns;
  for (std::uint32_t i = 0; i < out.connections; ++i) {
    if (pos >= file_size)
      w.fail(pos, "the bag header promises " + std::to_string(out.connections) +
                      " connection records; the file ends after " + std::to_string(i));
    const Record r = w.record(file, pos, pos, where_file);
    if (r.op != kOpConnection)
      w.fail(pos, "connection record " + std::to_string(i + 1) + " of the " + std::to_string(out.connections) +
                      " the bag header promises is a record of op " + std::to_string(r.op));
    conns.insert(w.u32(r, "conn", pos));
    w.field(r, "topic", 0, pos);
    if (r.data_len > kMaxRecordHeaderBytes)
      w.fail(pos, "a connection header of " + std::to_string(r.data_len) + " bytes (at most " +
                      std::to_string(kMaxRecordHeaderBytes) + ")");
    const std::vector<std::uint8_t> d = readData(in, w, r);
    Fields f;
    std::string why;
    if (!parseFields(d.data(), d.size(), &f, &why)) w.fail(pos, "connection header: " + why);
    pos = r.end();
  }
  for (std::uint32_t i = 0; i < out.chunks; ++i) {
    if (pos >= file_size)
      w.fail(pos, "the bag header promises " + std::to_string(out.chunks) +
                      " chunk-info records; the file ends after " + std::to_string(i));
    const Record r = w.record(file, pos, pos, where_file);
    if (r.op != kOpChunkInfo)
      w.fail(pos, "chunk-info record " + std::to_string(i + 1) + " of the " + std::to_string(out.chunks) +
                      " the bag header promises is a record of op " + std::to_string(r.op));
    const std::uint32_t ver = w.u32(r, "ver", pos);
    if (ver != 1) w.fail(pos, "field 'ver' of the chunk-info record is " + std::to_string(ver) + ", not 1");
    const std::uint64_t chunk_pos = w.u64(r, "chunk_pos", pos);
    w.u64(r, "start_time", pos);
    w.u64(r, "end_time", pos);
    const std::uint32_t count = w.u32(r, "count", pos);
    if (static_cast<std::uint64_t>(count) * 8 != r.data_len)
      w.fail(pos, "a chunk-info record of " + std::to_string(count) + " connections holds " +
                      std::to_string(r.data_len) + " bytes, not " + std::to_string(8ull * count));
    auto c = chunks.find(chunk_pos);
    if (c == chunks.end())
      w.fail(pos, "field 'chunk_pos' is " + std::to_string(chunk_pos) + ", where no chunk starts");
    if (c->second.named) w.fail(pos, "a second chunk-info record for the chunk at byte " + std::to_string(chunk_pos));
    c->second.named = true;
    const std::vector<std::uint8_t> d = readData(in, w, r);
    std::set<std::uint32_t> listed;
    for (std::uint32_t k = 0; k < count; ++k) listed.insert(le32(d.data() + 8 * static_cast<std::size_t>(k)));
    // librosbag reads one index record after the chunk per connection listed here.
    if (listed.size() != c->second.index_conns.size())
      w.fail(pos, "the chunk at byte " + std::to_string(chunk_pos) + " has " +
                      std::to_string(c->second.index_conns.size()) + " index records, but its chunk-info record lists " +
                      std::to_string(listed.size()) + " connections");
    pos = r.end();
  }
  if (pos != file_size)
    w.fail(pos, std::to_string(file_size - std::min(pos, file_size)) + " bytes after the last index record");
  for (const auto& [at, c] : chunks) {
    if (!c.named) w.fail(at, "a chunk that no chunk-info record names");
    for (std::uint32_t conn : c.index_conns)
      if (!conns.count(conn))
        w.fail(at, "an index record after this chunk is of connection " + std::to_string(conn) +
                       ", which the index does not define");
  }
  if (chunks.size() != out.chunks)
    w.fail(kMagicBytes, "the bag header promises " + std::to_string(out.chunks) + " chunks; the file holds " +
                            std::to_string(chunks.size()));
  return out;
}

}  // namespace monoscope::detail::ros1
