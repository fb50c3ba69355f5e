// The binary form of a State (dem/state.h) for checkpoints: a framed record (magic, format version, byte order,
// payload size and checksum) around every field with its size, so that a truncated, damaged or foreign file is
// refused with a message naming it instead of restarting a run from garbage. Decoding a State and handing it to
// Simulation(model, settings, state) continues the run that encoded it bit-identically (tests/dem/test_state_io).
// The engine does no file I/O: these functions make and read bytes; lab/checkpoint.h writes them to files.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "dem/state.h"

namespace stalklab::dem {

// A record that cannot be decoded; what() names the record's source (a file) and what is wrong with it.
class StateFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Appends fixed-size values, counted vectors and strings in the host's byte order (the frame records it).
class ByteWriter {
 public:
  template <class T>
  void value(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  // A count (u64) and the elements; T must have no padding (Vec3, Quat, doubles, integers).
  template <class T>
  void vector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    value<std::uint64_t>(v.size());
    bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void string(std::string_view s) {
    value<std::uint64_t>(s.size());
    bytes_.append(s.data(), s.size());
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// Reads what a ByteWriter wrote. Every read checks that the bytes are there; a failure throws StateFormatError
// "SOURCE: truncated or damaged: ... reading WHAT at byte N".
class ByteReader {
 public:
  ByteReader(std::string_view data, std::string source) : data_(data), source_(std::move(source)) {}
  template <class T>
  T value(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> vector(const char* what) {
    const std::uint64_t n = value<std::uint64_t>(what);
    if (n > (data_.size() - at_) / sizeof(T)) fail(std::string("truncated or damaged: ") + what + " claims " +
                                                  std::to_string(n) + " entries, more than the record holds");
    std::vector<T> v(static_cast<std::size_t>(n));
    if (n > 0) std::memcpy(v.data(), data_.data() + at_, static_cast<std::size_t>(n) * sizeof(T));
    at_ += static_cast<std::size_t>(n) * sizeof(T);
    return v;
  }
  std::string string(const char* what) {
    const std::uint64_t n = value<std::uint64_t>(what);
    need(n, what);
    std::string s(data_.substr(at_, static_cast<std::size_t>(n)));
    at_ += static_cast<std::size_t>(n);
    return s;
  }
  std::size_t remaining() const { return data_.size() - at_; }
  const std::string& source() const { return source_; }
  // Throws StateFormatError "SOURCE: why".
  [[noreturn]] void fail(const std::string& why) const;

 private:
  void need(std::uint64_t n, const char* what) const;
  std::string_view data_;
  std::size_t at_ = 0;
  std::string source_;
};

// A framed record: 8-byte magic, u32 format version, u32 byte-order mark, u64 payload size, u64 FNV-1a checksum of
// the payload, then the payload.
std::string frame_record(std::string_view magic, std::uint32_t version, const std::string& payload);
// The payload of a framed record; refuses (StateFormatError naming `source`) a wrong magic (`kind` names what was
// expected), another format version, another byte order, a size that is not the file's, and a checksum mismatch.
std::string_view unframe_record(std::string_view data, std::string_view magic, std::uint32_t version,
                                const std::string& source, const std::string& kind);

// The State's fields into / out of a record. read_state checks that the sizes agree with each other (every
// per-particle vector the same length, every per-bond one, the pair keys and springs, the wall and mesh
// histories); that they fit a model is checked where the State meets it (Simulation's constructor).
void write_state(ByteWriter& w, const State& s);
State read_state(ByteReader& r);

inline constexpr std::uint32_t kStateFormatVersion = 1;
// A State on its own as a framed record ("STLKSTAT"), and back.
std::string encode_state(const State& s);
State decode_state(std::string_view data, const std::string& source);

}  // namespace stalklab::dem
