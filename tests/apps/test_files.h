// Files for the apps tests: an empty folder per test and process, a whole file as text, and quick designs.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace stalklab::test {

// TMPDIR/stalklab_<name>_<pid>, emptied.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("stalklab_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The file's text ("" when it cannot be read).
inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

#ifdef STALKLAB_SOURCE_DIR
// Copies of bundled designs (examples/designs/NAME.toml) in `dir` on a very coarse stalk: 0.6 mm particles (about 300),
// the default stalk's bonds coarsened as `pick --particle-radius-mm` coarsens them, so that a run cuts the stalk
// in about a second and a half on one core. Returns the files.
inline std::vector<std::filesystem::path> coarse_designs(const std::filesystem::path& dir,
                                                         const std::vector<std::string>& names) {
  std::ofstream(dir / "coarse_stalk.toml")
      << "[stalk]\ndiameter_mm = 3.68\nlength_mm = 43.84\nparticle_radius_mm = 0.6\npacking = \"random\"\nseed = 1\n"
         "radius_spread = 0.1\nsolid_fraction = 0.58\n\n[bond]\nnormal_stiffness_N_per_m3 = 1.094377412e+11\n"
         "shear_stiffness_N_per_m3 = 3.01931197e+10\ntensile_strength_Pa = 16000000.0\nshear_strength_Pa = 2000000.0\n"
         "radius_mm = 0.54\n";
  std::vector<std::filesystem::path> files;
  for (const std::string& n : names) {
    files.push_back(dir / (n + ".toml"));
    std::ofstream(files.back()) << read_text(std::filesystem::path(STALKLAB_SOURCE_DIR) / "examples" / "designs" /
                                             (n + ".toml"))
                                << "\n[stalk]\nfile = \"coarse_stalk.toml\"\n";
  }
  return files;
}
#endif

}  // namespace stalklab::test
