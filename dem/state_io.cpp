#include "dem/state_io.h"

#include <sstream>

#include "dem/mesh_body.h"

namespace stalklab::dem {
namespace {

// The elements written as raw bytes have no padding, so that a record's bytes (and its checksum) are determined.
static_assert(sizeof(Vec3) == 3 * sizeof(double));
static_assert(sizeof(Quat) == 4 * sizeof(double));
static_assert(sizeof(MeshContactHistory) == 2 * sizeof(Vec3));

constexpr std::uint32_t kByteOrderMark = 0x01020304u;
constexpr std::size_t kMagicSize = 8;
constexpr std::size_t kHeaderSize = kMagicSize + 4 + 4 + 8 + 8;

std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string printable(std::string_view magic) {
  std::string s;
  for (const char c : magic) s += (c >= 32 && c < 127) ? c : '?';
  return s;
}

}  // namespace

void ByteReader::fail(const std::string& why) const { throw StateFormatError(source_ + ": " + why); }

void ByteReader::need(std::uint64_t n, const char* what) const {
  if (n <= data_.size() - at_) return;
  std::ostringstream os;
  os << "truncated or damaged: " << what << " needs " << n << " bytes at byte " << at_ << ", the record has "
     << data_.size() - at_ << " left";
  fail(os.str());
}

std::string frame_record(std::string_view magic, std::uint32_t version, const std::string& payload) {
  if (magic.size() != kMagicSize) throw std::logic_error("frame_record: the magic must have 8 characters");
  ByteWriter w;
  std::string out(magic);
  w.value(version);
  w.value(kByteOrderMark);
  w.value<std::uint64_t>(payload.size());
  w.value(fnv1a(payload));
  out += w.bytes();
  out += payload;
  return out;
}

std::string_view unframe_record(std::string_view data, std::string_view magic, std::uint32_t version,
                                const std::string& source, const std::string& kind) {
  auto fail = [&](const std::string& why) -> std::string_view { throw StateFormatError(source + ": " + why); };
  if (data.size() < kHeaderSize || data.substr(0, kMagicSize) != magic) {
    if (data.size() >= kMagicSize && data.substr(0, kMagicSize) != magic)
      fail("not a " + kind + " (it starts with \"" + printable(data.substr(0, kMagicSize)) + "\", expected \"" +
           std::string(magic) + "\")");
    fail("truncated: " + std::to_string(data.size()) + " bytes, shorter than a " + kind + "'s header (" +
         std::to_string(kHeaderSize) + " bytes)");
  }
  ByteReader r(data.substr(kMagicSize, kHeaderSize - kMagicSize), source);
  const auto file_version = r.value<std::uint32_t>("the format version");
  const auto mark = r.value<std::uint32_t>("the byte-order mark");
  const auto size = r.value<std::uint64_t>("the payload size");
  const auto checksum = r.value<std::uint64_t>("the checksum");
  if (mark != kByteOrderMark) fail("written on a machine of the other byte order; " + kind + "s do not travel between them");
  if (file_version != version)
    fail(kind + " format version " + std::to_string(file_version) + ", this build reads version " +
         std::to_string(version) + " only");
  const std::string_view payload = data.substr(kHeaderSize);
  if (payload.size() != size)
    fail(std::string(payload.size() < size ? "truncated" : "damaged (trailing bytes)") + ": the header announces " +
         std::to_string(size) + " bytes of payload, the file holds " + std::to_string(payload.size()));
  if (fnv1a(payload) != checksum) fail("damaged: the payload's checksum does not match the header's");
  return payload;
}

void write_state(ByteWriter& w, const State& s) {
  w.value(s.time);
  w.value(s.step);
  w.vector(s.position);
  w.vector(s.orientation);
  w.vector(s.velocity);
  w.vector(s.angular_velocity);
  w.vector(s.external_force);
  w.vector(s.fixed);
  w.vector(s.bond_fn);
  w.vector(s.bond_ft);
  w.vector(s.bond_mn);
  w.vector(s.bond_mt);
  w.vector(s.bond_normal);
  w.vector(s.bond_broken);
  w.vector(s.bond_contact_history);
  w.vector(s.pair_i);
  w.vector(s.pair_j);
  w.vector(s.pair_history);
  w.value<std::uint64_t>(s.wall_history.size());
  for (const auto& h : s.wall_history) w.vector(h);
  w.value<std::uint64_t>(s.mesh_history.size());
  for (const auto& h : s.mesh_history) w.vector(h);
  w.vector(s.force);
  w.vector(s.torque);
  w.value<std::uint8_t>(s.forces_evaluated ? 1 : 0);
}

State read_state(ByteReader& r) {
  State s;
  s.time = r.value<double>("time");
  s.step = r.value<std::int64_t>("step");
  s.position = r.vector<Vec3>("position");
  s.orientation = r.vector<Quat>("orientation");
  s.velocity = r.vector<Vec3>("velocity");
  s.angular_velocity = r.vector<Vec3>("angular_velocity");
  s.external_force = r.vector<Vec3>("external_force");
  s.fixed = r.vector<std::uint8_t>("fixed");
  s.bond_fn = r.vector<double>("bond_fn");
  s.bond_ft = r.vector<Vec3>("bond_ft");
  s.bond_mn = r.vector<double>("bond_mn");
  s.bond_mt = r.vector<Vec3>("bond_mt");
  s.bond_normal = r.vector<Vec3>("bond_normal");
  s.bond_broken = r.vector<std::uint8_t>("bond_broken");
  s.bond_contact_history = r.vector<Vec3>("bond_contact_history");
  s.pair_i = r.vector<int>("pair_i");
  s.pair_j = r.vector<int>("pair_j");
  s.pair_history = r.vector<Vec3>("pair_history");
  const auto n_walls = r.value<std::uint64_t>("the wall count");
  if (n_walls > r.remaining() / sizeof(std::uint64_t)) r.fail("damaged: " + std::to_string(n_walls) + " walls");
  for (std::uint64_t w = 0; w < n_walls; ++w) s.wall_history.push_back(r.vector<Vec3>("wall_history"));
  const auto n_meshes = r.value<std::uint64_t>("the mesh body count");
  if (n_meshes > r.remaining() / sizeof(std::uint64_t)) r.fail("damaged: " + std::to_string(n_meshes) + " mesh bodies");
  for (std::uint64_t k = 0; k < n_meshes; ++k) s.mesh_history.push_back(r.vector<MeshContactHistory>("mesh_history"));
  s.force = r.vector<Vec3>("force");
  s.torque = r.vector<Vec3>("torque");
  s.forces_evaluated = r.value<std::uint8_t>("forces_evaluated") != 0;

  // The sizes must agree with each other.
  auto check = [&](const char* field, std::size_t size, std::size_t expected, const char* like) {
    if (size == expected) return;
    std::ostringstream os;
    os << "damaged: State::" << field << " has " << size << " entries, " << like << " has " << expected;
    r.fail(os.str());
  };
  const std::size_t n = s.position.size(), nb = s.bond_fn.size(), np = s.pair_i.size();
  check("orientation", s.orientation.size(), n, "position");
  check("velocity", s.velocity.size(), n, "position");
  check("angular_velocity", s.angular_velocity.size(), n, "position");
  check("external_force", s.external_force.size(), n, "position");
  check("fixed", s.fixed.size(), n, "position");
  check("force", s.force.size(), n, "position");
  check("torque", s.torque.size(), n, "position");
  check("bond_ft", s.bond_ft.size(), nb, "bond_fn");
  check("bond_mn", s.bond_mn.size(), nb, "bond_fn");
  check("bond_mt", s.bond_mt.size(), nb, "bond_fn");
  check("bond_normal", s.bond_normal.size(), nb, "bond_fn");
  check("bond_broken", s.bond_broken.size(), nb, "bond_fn");
  check("bond_contact_history", s.bond_contact_history.size(), nb, "bond_fn");
  check("pair_j", s.pair_j.size(), np, "pair_i");
  check("pair_history", s.pair_history.size(), np, "pair_i");
  for (const auto& h : s.wall_history) check("wall_history[w]", h.size(), n, "position");
  for (const auto& h : s.mesh_history)
    check("mesh_history[k]", h.size(), n * kMaxMeshContactsPerParticle, "position times kMaxMeshContactsPerParticle");
  for (std::size_t k = 0; k < np; ++k)
    if (s.pair_i[k] < 0 || s.pair_j[k] < 0 || static_cast<std::size_t>(s.pair_i[k]) >= n ||
        static_cast<std::size_t>(s.pair_j[k]) >= n)
      r.fail("damaged: pair " + std::to_string(k) + " names a particle outside the " + std::to_string(n));
  return s;
}

std::string encode_state(const State& s) {
  ByteWriter w;
  write_state(w, s);
  return frame_record("STLKSTAT", kStateFormatVersion, w.bytes());
}

State decode_state(std::string_view data, const std::string& source) {
  ByteReader r(unframe_record(data, "STLKSTAT", kStateFormatVersion, source, "StalkLab state record"), source);
  State s = read_state(r);
  if (r.remaining() != 0) r.fail("damaged: " + std::to_string(r.remaining()) + " bytes after the state");
  return s;
}

}  // namespace stalklab::dem
