#include "gap/blindtest.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "common/atomic_file.h"
#include "common/units.h"

namespace stalklab::gap {
namespace fs = std::filesystem;
namespace {

double uniform(std::mt19937_64& g, double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); }
double signed_uniform(std::mt19937_64& g, double a, double b) {
  const double v = uniform(g, a, b);
  return std::bernoulli_distribution(0.5)(g) ? v : -v;
}

// The hidden effect's parameters: strong enough to matter against a few % of packing scatter, inside the fit bounds.
std::vector<double> draw_theta(const std::string& id, std::mt19937_64& g) {
  if (id.rfind("covariate:", 0) == 0) return {signed_uniform(g, 0.08, 0.2), signed_uniform(g, 0.12, 0.3)};
  if (id == "second_population") return {signed_uniform(g, 0.4, 0.9), signed_uniform(g, 0.5, 1.0)};
  if (id == "weibull_scatter") return {uniform(g, 0.3, 0.55)};
  if (id == "rate") return {signed_uniform(g, 0.08, 0.2)};
  if (id == "taper") return {uniform(g, 0.25, 0.45)};
  if (id == "ovality") return {uniform(g, 0.1, 0.22)};
  if (id == "uniform_strength") return {signed_uniform(g, 0.15, 0.35)};
  return {};
}

// Texture-analyser-like measurement of a clean engine curve: seating toe, gain error, AR(1) noise.
Curve measured_curve(const Curve& c, std::mt19937_64& g) {
  double fmax = 0.0;
  for (double f : c.force) fmax = std::max(fmax, f);
  const double toe = uniform(g, 0.05e-3, 0.25e-3);
  const double f0 = uniform(g, 0.01, 0.03) * fmax;
  const double gain = 1.0 + 0.02 * std::normal_distribution<double>(0.0, 1.0)(g);
  const double rho = 0.8, sd = 0.005 * fmax;
  std::normal_distribution<double> nd(0.0, 1.0);
  Curve m;
  m.format = "two-column";
  double e = sd * nd(g);
  double last_x = -1.0;
  for (std::size_t i = 0; i < c.displacement.size(); ++i) {
    const double f = std::max(0.0, c.force[i]);
    // Seating: a soft layer that closes as the force grows, toe (1 - exp(-F / f0)) of extra travel.
    const double x = c.displacement[i] + toe * (1.0 - std::exp(-f / std::max(f0, 1e-12)));
    e = rho * e + std::sqrt(1.0 - rho * rho) * sd * nd(g);
    if (x <= last_x) continue;  // the seating relaxes after failure: keep the travel increasing
    last_x = x;
    m.displacement.push_back(x);
    m.force.push_back(gain * c.force[i] + e);
  }
  return m;
}

// ---- SHA-256 (FIPS 180-4) ----
struct Sha256 {
  std::array<std::uint32_t, 8> h{0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  static std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }
  void block(const unsigned char* p) {
    static constexpr std::uint32_t k[64] = {
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5, 0xd807aa98, 0x12835b01,
        0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc,
        0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147,
        0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
        0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116, 0x1e376c08,
        0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3, 0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208,
        0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
    std::uint32_t w[64];
    for (int i = 0; i < 16; ++i)
      w[i] = (std::uint32_t(p[4 * i]) << 24) | (std::uint32_t(p[4 * i + 1]) << 16) | (std::uint32_t(p[4 * i + 2]) << 8) | p[4 * i + 3];
    for (int i = 16; i < 64; ++i) {
      const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t S1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
      const std::uint32_t ch = (e & f) ^ (~e & g);
      const std::uint32_t t1 = hh + S1 + ch + k[i] + w[i];
      const std::uint32_t S0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
      const std::uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
      const std::uint32_t t2 = S0 + maj;
      hh = g, g = f, f = e, e = d + t1, d = c, c = b, b = a, a = t1 + t2;
    }
    h[0] += a, h[1] += b, h[2] += c, h[3] += d, h[4] += e, h[5] += f, h[6] += g, h[7] += hh;
  }
};

}  // namespace

std::string sha256_hex(const std::string& data) {
  Sha256 s;
  std::string m = data;
  const std::uint64_t bits = static_cast<std::uint64_t>(data.size()) * 8;
  m.push_back(static_cast<char>(0x80));
  while (m.size() % 64 != 56) m.push_back('\0');
  for (int i = 7; i >= 0; --i) m.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
  for (std::size_t i = 0; i < m.size(); i += 64) s.block(reinterpret_cast<const unsigned char*>(m.data() + i));
  char out[65];
  for (int i = 0; i < 8; ++i) std::snprintf(out + 8 * i, 9, "%08x", s.h[i]);
  return std::string(out, 64);
}

std::vector<std::string> default_hidden_effects() {
  return {"covariate:moisture", "second_population", "weibull_scatter", "rate", "taper", "ovality"};
}

nlohmann::json TruthKey::to_json() const {
  nlohmann::json j;
  j["effect"] = effect;
  j["theta"] = theta;
  j["salt"] = salt;
  return j;
}

std::string TruthKey::hash() const { return sha256_hex(to_json().dump()); }

TruthKey generate_trial(SimRunner& truth, int trial, const BlindTestOptions& opt, const fs::path& dir,
                        const std::function<void(const std::string&)>& progress) {
  std::mt19937_64 g(opt.seed * 1000003ull + static_cast<std::uint64_t>(trial) * 7919ull);
  TruthKey key;
  // The hidden effect: none 20 %, the decoy 10 %, a real effect 70 % (equal shares).
  const std::vector<std::string> catalogue = opt.hidden.empty() ? default_hidden_effects() : opt.hidden;
  const double u = uniform(g, 0.0, 1.0);
  if (!opt.hidden.empty()) key.effect = catalogue[std::uniform_int_distribution<std::size_t>(0, catalogue.size() - 1)(g)];
  else if (u < 0.2) key.effect = "none";
  else if (u < 0.3) key.effect = "uniform_strength";
  else key.effect = catalogue[std::uniform_int_distribution<std::size_t>(0, catalogue.size() - 1)(g)];
  key.theta = draw_theta(key.effect, g);
  {
    std::ostringstream salt;
    salt << std::hex << g() << g();
    key.salt = salt.str();
  }
  fs::create_directories(dir / "curves");
  files::write_file_atomic(dir / "key_hash.txt", key.hash() + "\n");
  // Samples.
  const SimProtocol& proto = truth.protocol();
  const dem::StalkSpec base = proto.bend.stalk;
  const int n = opt.samples;
  Dataset ds;
  ds.manifest = dir / "manifest.csv";
  ds.numeric_covariates = {"moisture"};
  ds.group_covariates = {"batch"};
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<double> true_diameter(n);
  for (int i = 0; i < n; ++i) {
    Sample s;
    char id[32];
    std::snprintf(id, sizeof id, "S%02d", i + 1);
    s.id = id;
    s.test = TestKind::kBend;
    true_diameter[i] = base.diameter * (1.0 + opt.diameter_cv * nd(g));
    s.diameter = std::round((true_diameter[i] + 0.0) * 1e5) / 1e5;  // caliper: 0.01 mm
    s.span = proto.bend.rig.span;
    s.length = base.length;
    s.speed = std::exp(uniform(g, std::log(0.5e-3), std::log(10e-3)));
    s.numeric["moisture"] = uniform(g, 39.5, 46.0);
    s.labels["batch"] = std::string(1, static_cast<char>('A' + i % 3));
    ds.samples.push_back(s);
    key.sample_ids.push_back(s.id);
  }
  const std::vector<SampleContext> ctx = sample_contexts(ds);
  const bool has_effect = key.effect != "none";
  const Effect effect = has_effect ? effect_by_id(key.effect) : Effect{};
  std::vector<SimRequest> req;
  for (int i = 0; i < n; ++i) {
    SimRequest r;
    r.test = TestKind::kBend;
    r.stalk = base;
    r.stalk.diameter = true_diameter[i];
    r.stalk.seed = 100000 + 1000 * static_cast<std::uint64_t>(trial) + static_cast<std::uint64_t>(i);
    r.span = ds.samples[i].span;
    r.label = "trial " + std::to_string(trial) + " " + ds.samples[i].id + " without the effect";
    SimRequest with = r;
    if (has_effect) apply_knobs(effect.knobs(key.theta, ctx[i]), with.stalk);
    with.label = "trial " + std::to_string(trial) + " " + ds.samples[i].id;
    req.push_back(with);
    if (has_effect) req.push_back(r);
  }
  const std::vector<SimResult> res = truth.run(req, [&](int done, int total, int cached, const SimResult& last, const SimRequest& q) {
    if (!progress) return;
    std::ostringstream os;
    os << "truth runs " << done << "/" << total << " (" << cached << " cached): " << q.label << ", "
       << (last.ok ? "ok" : last.status);
    progress(os.str());
  });
  // The effect's signature for the localisation oracle: paired runs averaged over three packings.
  if (has_effect) {
    SampleContext c1;
    c1.z["moisture"] = 1.0;
    c1.log_speed = 1.0;
    std::vector<SimRequest> sreq;
    for (int k = 0; k < 3; ++k) {
      SimRequest r;
      r.test = TestKind::kBend;
      r.stalk = base;
      r.stalk.seed = 200000 + 1000 * static_cast<std::uint64_t>(trial) + static_cast<std::uint64_t>(k);
      r.span = proto.bend.rig.span;
      r.label = "trial " + std::to_string(trial) + " signature, packing " + std::to_string(k + 1) + " without";
      SimRequest w = r;
      apply_knobs(effect.knobs(key.theta, c1), w.stalk);
      w.label = "trial " + std::to_string(trial) + " signature, packing " + std::to_string(k + 1) + " with";
      sreq.push_back(r);
      sreq.push_back(w);
    }
    const std::vector<SimResult> sres = truth.run(sreq);
    FeatureValues sum{};
    std::array<int, kFeatureCount> cnt{};
    for (int k = 0; k < 3; ++k) {
      if (!sres[2 * k].ok || !sres[2 * k + 1].ok) continue;
      try {
        const FeatureValues a = curve_feature_values(extract_features(sres[2 * k + 1].curve), TestKind::kBend, proto.bend.rig.span, base.diameter);
        const FeatureValues b = curve_feature_values(extract_features(sres[2 * k].curve), TestKind::kBend, proto.bend.rig.span, base.diameter);
        for (int f = 0; f < kFeatureCount; ++f)
          if (std::isfinite(a[f]) && std::isfinite(b[f])) sum[f] += a[f] - b[f], ++cnt[f];
      } catch (const DataError&) {
      }
    }
    for (int f = 0; f < kFeatureCount; ++f) key.signature[f] = cnt[f] > 0 ? sum[f] / cnt[f] : std::numeric_limits<double>::quiet_NaN();
  }
  const int stride = has_effect ? 2 : 1;
  std::ostringstream manifest;
  manifest << "# blind-test trial " << trial << ": bending samples made by the engine; the hidden effect's key is\n"
           << "# committed in key_hash.txt (SHA-256) and revealed in key.json after the diagnosis\n"
           << "sample,test,file,diameter_mm,span_mm,speed_mm_per_s,length_mm,moisture,batch\n";
  manifest.precision(6);
  key.contribution.assign(n, FeatureValues{});
  for (int i = 0; i < n; ++i) {
    const SimResult& w = res[stride * i];
    if (!w.ok) throw std::runtime_error("blind test trial " + std::to_string(trial) + ": truth run " + req[stride * i].label + " " + w.status);
    std::mt19937_64 gi(g() ^ static_cast<std::uint64_t>(i));
    const Curve m = measured_curve(w.curve, gi);
    const std::string file = "curves/" + ds.samples[i].id + ".csv";
    write_curve_csv(m, dir / file);
    const Sample& s = ds.samples[i];
    manifest << s.id << ",bend," << file << ',' << s.diameter * 1e3 << ',' << s.span * 1e3 << ',' << s.speed * 1e3 << ','
             << s.length * 1e3 << ',' << s.numeric.at("moisture") << ',' << s.labels.at("batch") << '\n';
    if (has_effect) {
      const SimResult& wo = res[stride * i + 1];
      if (!wo.ok) throw std::runtime_error("blind test trial " + std::to_string(trial) + ": oracle run " + req[stride * i + 1].label + " " + wo.status);
      try {
        const FeatureValues a = curve_feature_values(extract_features(w.curve), TestKind::kBend, s.span, s.diameter);
        const FeatureValues b = curve_feature_values(extract_features(wo.curve), TestKind::kBend, s.span, s.diameter);
        for (int f = 0; f < kFeatureCount; ++f) key.contribution[i][f] = a[f] - b[f];
      } catch (const DataError&) {
        key.contribution[i].fill(std::numeric_limits<double>::quiet_NaN());
      }
    }
  }
  files::write_file_atomic(dir / "manifest.csv", manifest.str());
  return key;
}

namespace {

std::string oracle_phase_of(const TruthKey& key, const Diagnosis& d) {
  int best = -1;
  double top = 0.0;
  for (int f = 0; f < kFeatureCount; ++f) {
    const double z = std::abs(key.signature[f]) / d.noise_sd[f];
    if (std::isfinite(z) && z > top) top = z, best = f;
  }
  return best < 0 ? std::string() : to_string(feature_info(best).phase);
}

TrialResult trial_from_json(const nlohmann::json& j) {
  TrialResult t;
  t.trial = j.at("trial");
  t.hidden = j.at("hidden");
  t.theta = j.at("theta").get<std::vector<double>>();
  t.key_hash = j.at("key_hash");
  t.named = j.at("named");
  t.verdict = j.at("verdict");
  t.located = j.at("located");
  t.oracle_phase = j.at("oracle_phase");
  t.claimed_shrink = j.at("claimed_shrink");
  t.oracle_shrink = j.at("oracle_shrink");
  t.top1_hit = j.at("top1_hit");
  t.false_positive = j.at("false_positive");
  t.localised = j.at("localised");
  t.note = j.value("note", "");
  return t;
}

nlohmann::json trial_json(const TrialResult& t) {
  return {{"trial", t.trial}, {"hidden", t.hidden}, {"theta", t.theta}, {"key_hash", t.key_hash}, {"named", t.named},
          {"verdict", t.verdict}, {"located", t.located}, {"oracle_phase", t.oracle_phase},
          {"claimed_shrink", t.claimed_shrink}, {"oracle_shrink", t.oracle_shrink}, {"top1_hit", t.top1_hit},
          {"false_positive", t.false_positive}, {"localised", t.localised}, {"note", t.note}};
}

}  // namespace

BlindTestResult run_blindtest(SimRunner& model, SimRunner& truth, const BlindTestOptions& opt, const fs::path& out,
                              const std::function<void(const std::string&)>& progress) {
  BlindTestResult res;
  res.hard = opt.hard;
  fs::create_directories(out);
  const auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  SurrogatePlan plan;
  plan.packings = opt.packings;
  plan.diameter = model.protocol().bend.stalk.diameter;
  plan.knobs = opt.knobs;
  say("building the diagnoser's surrogate (" + std::to_string(opt.packings) + " packings x (1 + " +
      std::to_string(opt.knobs.empty() ? kKnobCount : static_cast<int>(opt.knobs.size())) + " knobs x 4 levels) runs)");
  const Surrogate sg = build_surrogate(model, TestKind::kBend, plan, progress);
  files::write_file_atomic(out / "surrogate.json", sg.to_json().dump(2));
  DiagnosisOptions dopt = opt.diagnosis;
  dopt.include_decoy = true;
  // The model is the truth's base calibration: trusted to within 5 % (what a calibration to another set of ten
  // samples leaves: a packing scatter near 0.17 over sqrt(10)), not recalibrated freely to each dataset, which
  // would absorb every effect's mean shift.
  if (!std::isfinite(dopt.calibration_sd)) dopt.calibration_sd = 0.05;
  for (int t = 0; t < opt.trials; ++t) {
    char name[32];
    std::snprintf(name, sizeof name, "trial_%03d", t);
    const fs::path dir = out / name;
    if (fs::exists(dir / "trial.json")) {
      res.trials.push_back(trial_from_json(nlohmann::json::parse(files::read_file_bytes(dir / "trial.json"))));
      say(std::string(name) + ": done earlier, read back");
      continue;
    }
    TrialResult tr;
    tr.trial = t;
    TruthKey key = generate_trial(truth, t, opt, dir, progress);
    tr.key_hash = key.hash();
    // The diagnosis sees the dataset only.
    const Dataset data = load_manifest(dir / "manifest.csv");
    std::vector<int> all(data.samples.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    const Diagnosis d = diagnose(data, all, sg, dopt);
    files::write_file_atomic(dir / "diagnosis.json", d.to_json().dump(2));
    // Then the key.
    nlohmann::json kj = key.to_json();
    kj["key_hash"] = tr.key_hash;
    for (int f = 0; f < kFeatureCount; ++f)
      kj["signature"][feature_info(f).name] = std::isfinite(key.signature[f]) ? nlohmann::json(key.signature[f]) : nlohmann::json();
    files::write_file_atomic(dir / "key.json", kj.dump(2));
    tr.hidden = key.effect;
    tr.theta = key.theta;
    tr.named = d.winner;
    tr.verdict = d.verdict;
    tr.located = d.located_phase;
    if (key.effect != "none") tr.oracle_phase = oracle_phase_of(key, d);
    for (const CandidateResult& c : d.ranking)
      if (c.named) tr.claimed_shrink = c.shrink_loo.estimate;
    tr.oracle_shrink = key.effect == "none" ? 0.0 : oracle_shrink(d, key.contribution, sg, dopt).estimate;
    const bool real = key.effect != "none" && key.effect != "uniform_strength";
    tr.top1_hit = real ? d.winner == key.effect : d.winner.empty();
    tr.false_positive = key.effect == "none" && !d.winner.empty();
    tr.localised = real && !tr.oracle_phase.empty() && d.located_phase == tr.oracle_phase;
    if (key.effect == "uniform_strength") {
      for (const CandidateResult& c : d.ranking)
        if (c.effect == "uniform_strength" && c.identifiable) tr.note = "decoy NOT flagged non-identifiable";
    }
    files::write_file_atomic(dir / "trial.json", trial_json(tr).dump(2));
    say(std::string(name) + ": hidden " + tr.hidden + ", named " + (tr.named.empty() ? "none" : tr.named) + ", located " +
        (tr.located.empty() ? "-" : tr.located) + " (oracle " + (tr.oracle_phase.empty() ? "-" : tr.oracle_phase) + ")");
    res.trials.push_back(tr);
  }
  int hits = 0, fps = 0, locs = 0, decoy_ok = 0;
  double err = 0.0;
  for (const TrialResult& t : res.trials) {
    if (t.hidden == "none") ++res.none_trials, fps += t.false_positive ? 1 : 0;
    else if (t.hidden == "uniform_strength") ++res.decoy_trials, decoy_ok += (t.named.empty() && t.note.empty()) ? 1 : 0;
    else ++res.effect_trials, hits += t.top1_hit ? 1 : 0, locs += t.localised ? 1 : 0;
    err += std::abs(t.claimed_shrink - t.oracle_shrink);
  }
  res.top1_accuracy = res.effect_trials > 0 ? static_cast<double>(hits) / res.effect_trials : 0.0;
  res.localisation_accuracy = res.effect_trials > 0 ? static_cast<double>(locs) / res.effect_trials : 0.0;
  res.false_positive_rate = res.none_trials > 0 ? static_cast<double>(fps) / res.none_trials : 0.0;
  res.decoy_accuracy = res.decoy_trials > 0 ? static_cast<double>(decoy_ok) / res.decoy_trials : 0.0;
  res.shrink_error_mean = res.trials.empty() ? 0.0 : err / static_cast<double>(res.trials.size());
  res.engine_runs = model.runs() + (&model == &truth ? 0 : truth.runs());
  return res;
}

nlohmann::json BlindTestResult::to_json() const {
  nlohmann::json j;
  j["trials"] = static_cast<int>(trials.size());
  j["effect_trials"] = effect_trials;
  j["none_trials"] = none_trials;
  j["decoy_trials"] = decoy_trials;
  j["top1_accuracy"] = top1_accuracy;
  j["false_positive_rate"] = false_positive_rate;
  j["localisation_accuracy"] = localisation_accuracy;
  j["shrink_error_mean"] = shrink_error_mean;
  j["decoy_accuracy"] = decoy_accuracy;
  j["hard_mode"] = hard;
  j["wall_s"] = wall_s;
  j["engine_runs"] = engine_runs;
  j["targets"] = {{"top1_accuracy", ">= 0.8"}, {"false_positive_rate", "<= 0.1"}, {"localisation_accuracy", ">= 0.9"},
                  {"shrink_error_mean", "<= 0.1"}};
  for (const TrialResult& t : trials) j["trial_results"].push_back(trial_json(t));
  return j;
}

std::string BlindTestResult::markdown() const {
  std::ostringstream os;
  os.precision(3);
  os << "# Gap diagnosis: blind test" << (hard ? " (hard mode: the truth at another particle size)" : "") << "\n\n"
     << "| score | value | target |\n|---|---:|---|\n"
     << "| trials | " << trials.size() << " (" << effect_trials << " with a real effect, " << none_trials << " without, "
     << decoy_trials << " decoy) | |\n"
     << "| top-1 accuracy | " << top1_accuracy << " | >= 0.8 |\n"
     << "| false-positive rate | " << false_positive_rate << " | <= 0.1 |\n"
     << "| localisation accuracy | " << localisation_accuracy << " | >= 0.9 |\n"
     << "| mean shrink error against the oracle | " << shrink_error_mean << " | <= 0.1 |\n"
     << "| decoy trials with nothing named | " << decoy_accuracy << " | |\n\n"
     << "| trial | hidden | parameters | named | verdict | located | oracle phase | claimed shrink | oracle shrink | key hash |\n"
     << "|---:|---|---|---|---|---|---|---:|---:|---|\n";
  for (const TrialResult& t : trials) {
    os << "| " << t.trial << " | " << t.hidden << " | ";
    for (std::size_t q = 0; q < t.theta.size(); ++q) os << (q ? ", " : "") << t.theta[q];
    os << " | " << (t.named.empty() ? "none" : t.named) << " | " << t.verdict << " | " << (t.located.empty() ? "-" : t.located)
       << " | " << (t.oracle_phase.empty() ? "-" : t.oracle_phase) << " | " << t.claimed_shrink << " | " << t.oracle_shrink
       << " | `" << t.key_hash.substr(0, 12) << "` |" << (t.note.empty() ? "" : " " + t.note) << "\n";
  }
  return os.str();
}

}  // namespace stalklab::gap
