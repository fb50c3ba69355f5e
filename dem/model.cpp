#include "dem/model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "dem/cell_grid.h"
#include "dem/constants.h"

namespace stalklab::dem {
namespace {
[[noreturn]] void fail(const std::string& field, double value, const char* valid) {
  std::ostringstream os;
  os << "bond." << field << " = " << value << " is invalid (valid: " << valid << ")";
  throw std::invalid_argument(os.str());
}
}  // namespace

const char* to_string(BreakMode mode) {
  switch (mode) {
    case BreakMode::kTension: return "tension";
    case BreakMode::kShear: return "shear";
    case BreakMode::kBending: return "bending";
    case BreakMode::kTorsion: return "torsion";
    case BreakMode::kSeparation: return "separation";
    case BreakMode::kNone: break;
  }
  return "none";
}

void BondParams::validate() const {
  if (!(normal_stiffness > 0.0) || !std::isfinite(normal_stiffness)) fail("normal_stiffness", normal_stiffness, "> 0 N/m^3");
  if (!(shear_stiffness >= 0.0) || !std::isfinite(shear_stiffness)) fail("shear_stiffness", shear_stiffness, ">= 0 N/m^3");
  if (!(tensile_strength > 0.0)) fail("tensile_strength", tensile_strength, "> 0 Pa");
  if (!(shear_strength > 0.0)) fail("shear_strength", shear_strength, "> 0 Pa");
  if (radius_scale < 0.0 || !std::isfinite(radius_scale)) fail("radius_scale", radius_scale, ">= 0");
  if (radius_scale == 0.0 && !(radius > 0.0)) fail("radius", radius, "> 0 m (or set radius_scale > 0)");
  if (!(contact_radius_scale >= 1.0 && contact_radius_scale < 2.0))
    fail("contact_radius_scale", contact_radius_scale, "1 <= scale < 2");
  if (!(separation_loss_scale == 0.0 || (separation_loss_scale >= 1.0 && separation_loss_scale < 2.0)))
    fail("separation_loss_scale", separation_loss_scale, "0 (off) or 1 <= scale < 2");
  // Bonds form up to contact_radius_scale (R_i + R_j) (random stalk packings: 1.05); a smaller separation distance
  // would drop those bonds on the first step.
  if (separation_loss_scale != 0.0 && separation_loss_scale < contact_radius_scale) {
    char formation[32];
    std::snprintf(formation, sizeof formation, "%.6g", contact_radius_scale);
    const std::string valid = "0 (off) or at least the formation's contact_radius_scale " + std::string(formation) +
                              ", else bonds formed in the gap are lost at once";
    fail("separation_loss_scale", separation_loss_scale, valid.c_str());
  }
}

BondConstants make_bond_constants(double kn, double kt, double radius, double sigma_max, double tau_max,
                                  double shear_moment_factor) {
  BondConstants c;
  c.radius = radius;
  c.area = kPi * radius * radius;
  c.polar = 0.5 * kPi * radius * radius * radius * radius;
  c.kn_area = kn * c.area;
  c.kt_area = kt * c.area;
  c.kn_inertia = kn * 0.5 * c.polar;
  c.kt_polar = kt * c.polar;
  c.sigma_max = sigma_max;
  c.tau_max = tau_max;
  c.shear_moment_factor = shear_moment_factor;
  c.inv_area = 1.0 / c.area;
  c.bend_scale = 2.0 * radius / c.polar;
  c.twist_scale = shear_moment_factor * radius / c.polar;
  return c;
}

double Model::total_mass_unscaled() const {
  double m = 0.0;
  for (std::size_t i = 0; i < mass.size(); ++i) m += mass[i] / mass_scale[i];
  return m;
}
double Model::total_mass() const {
  double m = 0.0;
  for (double v : mass) m += v;
  return m;
}
double Model::max_radius() const { return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end()); }
double Model::min_radius() const { return radius.empty() ? 0.0 : *std::min_element(radius.begin(), radius.end()); }

MaterialIndex ModelBuilder::add_material(const Material& m) {
  m.validate();
  materials_.push_back(m);
  return static_cast<MaterialIndex>(materials_.size() - 1);
}

void ModelBuilder::set_interaction(MaterialIndex a, MaterialIndex b, const InteractionProperties& p) {
  p.validate();
  interactions_.push_back({{std::min(a, b), std::max(a, b)}, p});
}

std::uint16_t ModelBuilder::add_group(const std::string& name) {
  groups_.push_back({name});
  return static_cast<std::uint16_t>(groups_.size() - 1);
}

ParticleIndex ModelBuilder::add_particle(const Vec3& position, double radius, MaterialIndex material,
                                         std::uint16_t group) {
  if (!(radius > 0.0) || !std::isfinite(radius)) throw std::invalid_argument("particle radius must be > 0 m");
  if (!std::isfinite(position.x) || !std::isfinite(position.y) || !std::isfinite(position.z))
    throw std::invalid_argument("particle position must be finite");
  position_.push_back(position);
  radius_.push_back(radius);
  material_.push_back(material);
  group_.push_back(group);
  bond_scale_.push_back(1.0);
  mass_scale_.push_back(1.0);
  return static_cast<ParticleIndex>(radius_.size() - 1);
}

void ModelBuilder::set_bond_scale(ParticleIndex i, double scale) {
  if (i < 0 || i >= n_particles())
    throw std::invalid_argument("set_bond_scale: particle " + std::to_string(i) + " does not exist");
  if (!(scale > 0.0 && scale <= 1e3)) throw std::invalid_argument("set_bond_scale: scale must lie in (0, 1000]");
  bond_scale_[static_cast<std::size_t>(i)] = scale;
}

void ModelBuilder::bond_material(MaterialIndex material, const BondParams& params) {
  params.validate();
  bonded_.push_back({material, params});
}

void ModelBuilder::check_bond_rule(MaterialIndex material, int group, const BondParams& params, const char* what) const {
  params.validate();
  bool bonded = false;
  for (const auto& entry : bonded_) bonded = bonded || entry.first == material;
  if (!bonded) throw std::invalid_argument(std::string(what) + ": material " + std::to_string(material) +
                                           " has no bonds (call bond_material first)");
  if (group >= static_cast<int>(groups_.size()))
    throw std::invalid_argument(std::string(what) + ": group " + std::to_string(group) + " does not exist");
}

void ModelBuilder::bond_group(MaterialIndex material, std::uint16_t group, const BondParams& params) {
  check_bond_rule(material, group, params, "bond_group");
  for (const BondRule& g : bond_rules_)
    if (g.material == material && g.group == group && g.cos_min == 0.0)
      throw std::invalid_argument("bond_group: group '" + groups_[group].name + "' already has its own bonds");
  bond_rules_.push_back({material, group, Vec3{}, 0.0, params});
}

void ModelBuilder::bond_direction(MaterialIndex material, const Vec3& axis, double max_angle, const BondParams& params,
                                  int group) {
  check_bond_rule(material, group, params, "bond_direction");
  const double len = norm(axis);
  if (!(len > 0.0) || !std::isfinite(len)) throw std::invalid_argument("bond_direction: the axis must be a non-zero vector");
  if (!(max_angle > 0.0 && max_angle < 0.5 * kPi))
    throw std::invalid_argument("bond_direction: max_angle must lie in (0, pi/2) rad");
  bond_rules_.push_back({material, group, (1.0 / len) * axis, std::cos(max_angle), params});
}

void ModelBuilder::set_mass_scale(ParticleIndex i, double factor) {
  if (i < 0 || i >= n_particles())
    throw std::invalid_argument("set_mass_scale: particle " + std::to_string(i) + " does not exist");
  if (!(factor >= 1.0 && factor <= 1e6)) throw std::invalid_argument("set_mass_scale: factor must lie in [1, 1e6]");
  mass_scale_[static_cast<std::size_t>(i)] = factor;
}

void ModelBuilder::set_bond_strength_factor(std::function<double(ParticleIndex, ParticleIndex)> factor) {
  strength_factor_ = std::move(factor);
}

void ModelBuilder::set_density_scale(double s) {
  if (!(s >= 1.0) || !std::isfinite(s)) throw std::invalid_argument("density_scale must be >= 1 (mass scaling)");
  density_scale_ = s;
}

std::vector<std::pair<int, int>> find_close_pairs(const std::vector<Vec3>& position, const std::vector<double>& radius,
                                                  double cutoff_scale, double extra) {
  const int n = static_cast<int>(position.size());
  std::vector<std::pair<int, int>> pairs;
  if (n == 0) return pairs;
  const double r_max = *std::max_element(radius.begin(), radius.end());
  CellGrid grid;
  grid.build(position, 2.0 * r_max * cutoff_scale + extra);
  for (int i = 0; i < n; ++i) {
    const std::size_t first = pairs.size();
    grid.for_each_near(position[i], [&](int j) {
      if (j <= i) return;
      const double cut = cutoff_scale * (radius[i] + radius[j]) + extra;
      if (norm2(position[j] - position[i]) <= cut * cut) pairs.push_back({i, j});
    });
    std::sort(pairs.begin() + static_cast<std::ptrdiff_t>(first), pairs.end());
  }
  return pairs;
}

std::shared_ptr<const Model> ModelBuilder::build() const {
  auto model = std::make_shared<Model>();
  Model& m = *model;
  const int n = n_particles();
  const int nm = static_cast<int>(materials_.size());
  if (nm == 0) throw std::invalid_argument("model has no material");
  if (groups_.empty()) m.groups = {{"default"}};
  else m.groups = groups_;
  for (int i = 0; i < n; ++i) {
    if (material_[i] < 0 || material_[i] >= nm) throw std::invalid_argument("particle material index out of range");
    if (group_[i] >= m.groups.size()) throw std::invalid_argument("particle group index out of range");
  }
  m.materials = materials_;
  m.pair.resize(static_cast<std::size_t>(nm) * nm);
  for (int a = 0; a < nm; ++a)
    for (int b = 0; b < nm; ++b) {
      InteractionProperties p;  // default unless set
      for (const auto& [key, props] : interactions_)
        if (key.first == std::min(a, b) && key.second == std::max(a, b)) p = props;
      m.pair[static_cast<std::size_t>(a) * nm + b] = make_contact_coefficients(materials_[a], materials_[b], p);
    }

  m.radius = radius_;
  m.material = material_;
  m.group = group_;
  m.initial_position = position_;
  m.mass.resize(n);
  m.mass_scale.resize(n);
  m.inv_mass.resize(n);
  m.inertia.resize(n);
  m.inv_inertia.resize(n);
  for (int i = 0; i < n; ++i) {
    const double r = radius_[i];
    m.mass_scale[i] = density_scale_ * mass_scale_[i];
    const double mass = m.mass_scale[i] * materials_[material_[i]].density * (4.0 / 3.0) * kPi * r * r * r;
    m.mass[i] = mass;
    m.inv_mass[i] = 1.0 / mass;
    m.inertia[i] = kSphereInertiaFactor * mass * r * r;
    m.inv_inertia[i] = 1.0 / m.inertia[i];
  }

  // Bond formation at the formation time (these positions): EDEM forms a bond between two particles of a bonded
  // material whose surfaces lie within the contact radius; forces and moments start at zero.
  for (const auto& [mat, material_params] : bonded_) {
    for (const auto& [i, j] : find_close_pairs(position_, radius_, material_params.contact_radius_scale, 0.0)) {
      if (material_[i] != mat || material_[j] != mat) continue;
      const Vec3 d = position_[j] - position_[i];
      const double dist = norm(d);
      if (!(dist > 0.0)) throw std::invalid_argument("two bonded particles share one position");
      const BondParams* own = &material_params;
      for (const BondRule& g : bond_rules_) {
        if (g.material != mat) continue;
        if (g.group >= 0 && (group_[i] != g.group || group_[j] != g.group)) continue;
        if (g.cos_min > 0.0 && std::abs(dot(d, g.axis)) < g.cos_min * dist) continue;
        own = &g.params;
      }
      const BondParams& params = *own;
      // Bond size scale (set_bond_scale): R_B follows the smaller end, k_n and k_t the bond's length.
      const double si = bond_scale_[i], sj = bond_scale_[j];
      const double stiffness_factor = 2.0 / (si + sj);  // 1 / s exactly when si == sj
      const double rb = params.radius_scale > 0.0 ? params.radius_scale * std::min(radius_[i], radius_[j])
                                                  : params.radius * std::min(si, sj);
      BondConstants c = make_bond_constants(
          params.normal_stiffness * stiffness_factor, params.shear_stiffness * stiffness_factor, rb,
          params.tensile_strength,
          params.shear_strength,
          params.shear_criterion == ShearCriterion::kPaperPrinted ? 2.0 : 1.0);
      c.axial_magnitude = params.normal_criterion == NormalCriterion::kAxialMagnitude ? 1.0 : 0.0;
      c.separation_scale = params.separation_loss_scale;
      int type = kNone;
      for (int t = static_cast<int>(m.bond_types.size()) - 1; t >= 0 && t >= static_cast<int>(m.bond_types.size()) - 8; --t) {
        const BondConstants& o = m.bond_types[t];
        if (o.radius == c.radius && o.kn_area == c.kn_area && o.kt_area == c.kt_area && o.sigma_max == c.sigma_max &&
            o.tau_max == c.tau_max && o.shear_moment_factor == c.shear_moment_factor &&
            o.axial_magnitude == c.axial_magnitude && o.separation_scale == c.separation_scale) { type = t; break; }
      }
      if (type == kNone) {
        m.bond_types.push_back(c);
        type = static_cast<int>(m.bond_types.size()) - 1;
      }
      m.bond_i.push_back(i);
      m.bond_j.push_back(j);
      m.bond_type.push_back(type);
      m.bond_rest_length.push_back(dist);
      m.bond_initial_normal.push_back((1.0 / dist) * d);
    }
  }
  if (strength_factor_) {
    m.bond_strength_factor.resize(static_cast<std::size_t>(m.n_bonds()));
    for (int b = 0; b < m.n_bonds(); ++b) {
      const double f = strength_factor_(m.bond_i[b], m.bond_j[b]);
      if (!(f > 0.0) || !std::isfinite(f)) {
        std::ostringstream os;
        os << "bond strength factor of particles " << m.bond_i[b] << " and " << m.bond_j[b] << " is " << f
           << " (valid: > 0, finite)";
        throw std::invalid_argument(os.str());
      }
      m.bond_strength_factor[static_cast<std::size_t>(b)] = f;
    }
  }
  for (int b = 0; b < m.n_bonds(); ++b) {
    const int i = m.bond_i[b], j = m.bond_j[b];
    m.bond_r_eff.push_back(m.radius[i] * m.radius[j] / (m.radius[i] + m.radius[j]));
    m.bond_m_eff.push_back(m.mass[i] * m.mass[j] / (m.mass[i] + m.mass[j]));
  }
  // CSR incidence, ascending bond index per particle.
  const int nb = m.n_bonds();
  m.bond_offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int b = 0; b < nb; ++b) {
    ++m.bond_offsets[m.bond_i[b] + 1];
    ++m.bond_offsets[m.bond_j[b] + 1];
  }
  for (int i = 0; i < n; ++i) m.bond_offsets[i + 1] += m.bond_offsets[i];
  m.bond_incidence.resize(static_cast<std::size_t>(2) * nb);
  std::vector<int> fill(m.bond_offsets.begin(), m.bond_offsets.end() - 1);
  for (int b = 0; b < nb; ++b) {
    m.bond_incidence[fill[m.bond_i[b]]++] = 2 * b;
    m.bond_incidence[fill[m.bond_j[b]]++] = 2 * b + 1;
  }
  m.bond_partners.resize(m.bond_incidence.size());
  for (int i = 0; i < n; ++i) {
    for (int q = m.bond_offsets[i]; q < m.bond_offsets[i + 1]; ++q) {
      const int b = m.bond_incidence[q] >> 1;
      m.bond_partners[q] = (m.bond_incidence[q] & 1) ? m.bond_i[b] : m.bond_j[b];
    }
    std::sort(m.bond_partners.begin() + m.bond_offsets[i], m.bond_partners.begin() + m.bond_offsets[i + 1]);
  }
  return model;
}

}  // namespace stalklab::dem
