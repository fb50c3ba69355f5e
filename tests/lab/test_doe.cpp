// Designs of experiments, factor coding and design-table reading.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lab/design_table.h"
#include "tests/lab/reference_tables.h"
#include "lab/doe.h"
#include "lab/rsm.h"

namespace stalklab::lab {
namespace {

int count_equal(const Eigen::VectorXd& v, double value) {
  return static_cast<int>((v.array() == value).count());
}

std::set<std::vector<double>> row_set(const Eigen::MatrixXd& m) {
  std::set<std::vector<double>> rows;
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    std::vector<double> row(static_cast<std::size_t>(m.cols()));
    for (Eigen::Index c = 0; c < m.cols(); ++c) row[static_cast<std::size_t>(c)] = m(r, c);
    rows.insert(row);
  }
  return rows;
}

Eigen::Index quadratic_rank(const Eigen::MatrixXd& design) {
  const Eigen::MatrixXd xm = model_matrix(design, model_terms(ModelKind::kQuadratic, static_cast<int>(design.cols())));
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(xm);
  return qr.rank();
}

// ---- Box-Behnken ----

TEST(Doe, BoxBehnken3HasTwelveEdgePointsAndBalancedFactors) {
  const Eigen::MatrixXd d = box_behnken(3, 5);
  ASSERT_EQ(d.rows(), 17);
  ASSERT_EQ(d.cols(), 3);
  int centre = 0;
  for (Eigen::Index r = 0; r < d.rows(); ++r) {
    const int nonzero = static_cast<int>((d.row(r).array() != 0.0).count());
    if (nonzero == 0) {
      ++centre;
      continue;
    }
    EXPECT_EQ(nonzero, 2) << "edge point " << r << " must have exactly two factors off centre";
    for (Eigen::Index c = 0; c < 3; ++c) EXPECT_TRUE(d(r, c) == 0.0 || std::fabs(d(r, c)) == 1.0);
  }
  EXPECT_EQ(centre, 5);
  EXPECT_EQ(row_set(d.topRows(12)).size(), 12u) << "the 12 edge points are distinct";
  for (Eigen::Index c = 0; c < 3; ++c) {
    EXPECT_EQ(count_equal(d.col(c), -1.0), 4);
    EXPECT_EQ(count_equal(d.col(c), 1.0), 4);
    EXPECT_EQ(count_equal(d.col(c), 0.0), 4 + 5);
  }
  EXPECT_EQ(quadratic_rank(d), 10);
}

TEST(Doe, BoxBehnken3IsThePapersTable4Design) {
  const DesignTable table = reference_table("bending_bbd_results_edem.csv");
  Eigen::MatrixXd paper(static_cast<Eigen::Index>(table.num_rows()), 3);
  const std::vector<std::string> cols{"kn_code", "kt_code", "Rj_code"};
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t r = 0; r < table.num_rows(); ++r)
      paper(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = table.column(cols[c])[r];
  const Eigen::MatrixXd d = box_behnken(3, 5);
  EXPECT_EQ(row_set(d), row_set(paper));
}

TEST(Doe, BoxBehnkenLargerDesigns) {
  const std::map<int, int> edge_runs{{4, 24}, {5, 40}, {6, 48}, {7, 56}};
  for (const auto& [k, runs] : edge_runs) {
    const Eigen::MatrixXd d = box_behnken(k, 3);
    EXPECT_EQ(d.rows(), runs + 3) << "k = " << k;
    EXPECT_EQ(row_set(d.topRows(runs)).size(), static_cast<std::size_t>(runs)) << "k = " << k;
    const int off_centre = k <= 5 ? 2 : 3;
    for (Eigen::Index r = 0; r < runs; ++r)
      EXPECT_EQ((d.row(r).array() != 0.0).count(), off_centre) << "k = " << k << " run " << r;
    for (Eigen::Index c = 0; c < k; ++c) {
      EXPECT_EQ(count_equal(d.col(c), -1.0), count_equal(d.col(c), 1.0)) << "k = " << k;
      EXPECT_EQ(count_equal(d.col(c), 1.0), count_equal(d.col(0), 1.0)) << "every factor equally often off centre";
    }
    EXPECT_EQ(quadratic_rank(d), (k + 1) * (k + 2) / 2) << "the full quadratic is estimable, k = " << k;
  }
  EXPECT_THROW(box_behnken(2, 1), std::invalid_argument);
  EXPECT_THROW(box_behnken(8, 1), std::invalid_argument);
}

// ---- full factorial and central composite ----

TEST(Doe, FullFactorialIsThePapersTable7Layout) {
  const DesignTable levels = reference_table("shear_levels.csv");
  const DesignTable results = reference_table("shear_results_edem.csv");
  const std::vector<Factor> factors = factors_from_levels_table(levels);
  const Eigen::MatrixXd natural = to_natural(factors, full_factorial({3, 3}));
  ASSERT_EQ(natural.rows(), static_cast<Eigen::Index>(results.num_rows()));
  for (Eigen::Index r = 0; r < natural.rows(); ++r) {
    EXPECT_DOUBLE_EQ(natural(r, 0), results.column("sigma_max_Pa")[static_cast<std::size_t>(r)]) << "run " << r;
    EXPECT_DOUBLE_EQ(natural(r, 1), results.column("tau_max_Pa")[static_cast<std::size_t>(r)]) << "run " << r;
  }
  const Eigen::MatrixXd mixed = full_factorial({2, 4});
  EXPECT_EQ(mixed.rows(), 8);
  EXPECT_DOUBLE_EQ(mixed(1, 1), -1.0 / 3.0);
  EXPECT_THROW(full_factorial({3, 1}), std::invalid_argument);
}

TEST(Doe, CentralCompositeFaceCentredAndRotatable) {
  const Eigen::MatrixXd face = central_composite(3, CcdAlpha::kFaceCentred, 6);
  EXPECT_EQ(face.rows(), 8 + 6 + 6);
  for (Eigen::Index c = 0; c < 3; ++c) {
    EXPECT_EQ(count_equal(face.col(c), -1.0) + count_equal(face.col(c), 0.0) + count_equal(face.col(c), 1.0), face.rows())
        << "face-centred: three levels only";
    EXPECT_NEAR(face.col(c).sum(), 0.0, 1e-12);
  }
  const double alpha = ccd_alpha(3, CcdAlpha::kRotatable);
  EXPECT_NEAR(alpha, 1.681793, 1e-6);
  const Eigen::MatrixXd rot = central_composite(3, CcdAlpha::kRotatable, 6);
  EXPECT_EQ(rot.rows(), 20);
  EXPECT_NEAR(rot.col(0).maxCoeff(), alpha, 1e-12);
  // Rotatability (Box & Hunter 1957): pure fourth moments are three times the mixed ones, [iiii] = 3 [iijj].
  const double m4 = rot.col(0).array().pow(4).sum();
  const double m22 = (rot.col(0).array().square() * rot.col(1).array().square()).sum();
  EXPECT_NEAR(m4, 3.0 * m22, 1e-9);
  EXPECT_GT(std::fabs(face.col(0).array().pow(4).sum() - 3.0 * (face.col(0).array().square() * face.col(1).array().square()).sum()), 1.0)
      << "the face-centred design is not rotatable";
  EXPECT_EQ(quadratic_rank(rot), 10);
}

// ---- Latin hypercube ----

TEST(Doe, LatinHypercubeHitsEachStratumOnce) {
  constexpr int kN = 25, kK = 4;
  const Eigen::MatrixXd d = latin_hypercube(kN, kK, 42);
  ASSERT_EQ(d.rows(), kN);
  ASSERT_EQ(d.cols(), kK);
  for (Eigen::Index c = 0; c < kK; ++c) {
    std::vector<int> hits(kN, 0);
    for (Eigen::Index r = 0; r < kN; ++r) {
      ASSERT_GE(d(r, c), -1.0);
      ASSERT_LT(d(r, c), 1.0);
      ++hits[static_cast<std::size_t>(std::floor((d(r, c) + 1.0) / 2.0 * kN))];
    }
    for (int s = 0; s < kN; ++s) EXPECT_EQ(hits[static_cast<std::size_t>(s)], 1) << "factor " << c << " stratum " << s;
  }
  EXPECT_EQ(latin_hypercube(kN, kK, 42), d) << "deterministic for a seed";
  EXPECT_NE(latin_hypercube(kN, kK, 43), d);
  EXPECT_NE(d.col(0), d.col(1)) << "factors are permuted independently";
}

TEST(Doe, PortableUniformMappings) {
  // mt19937_64's first output for the default seed 5489 is fixed by the C++ standard; our mapping uses its top
  // 53 bits, so the value is the same on every standard library.
  std::mt19937_64 engine;
  EXPECT_EQ(uniform_unit(engine), static_cast<double>(14514284786278117030ULL >> 11) * 0x1.0p-53);
  std::mt19937_64 e2(9);
  std::vector<int> counts(3, 0);
  constexpr int kDraws = 30000;
  for (int i = 0; i < kDraws; ++i) ++counts[static_cast<std::size_t>(uniform_below(e2, 3))];
  for (int c : counts) EXPECT_NEAR(c, kDraws / 3.0, 5.0 * std::sqrt(kDraws * (1.0 / 3) * (2.0 / 3)));
  EXPECT_THROW(uniform_below(e2, 0), std::invalid_argument);
}

// ---- coding ----

TEST(Doe, CodedNaturalRoundTripSymmetricLevels) {
  const DesignTable levels = reference_table("bending_bbd_levels.csv");
  const std::vector<Factor> f = factors_from_levels_table(levels);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].name, "kn_N_per_m3");
  EXPECT_DOUBLE_EQ(f[0].to_natural(-1.0), 5e9);
  EXPECT_DOUBLE_EQ(f[0].to_natural(0.0), 4.525e11);
  EXPECT_DOUBLE_EQ(f[0].to_natural(1.0), 9e11);
  // The paper's calibrated parameters in Table 3's coding are its quoted coded point (0.598, -0.059, -0.700).
  EXPECT_NEAR(f[0].to_coded(7.201e11), 0.598, 5e-4);
  EXPECT_NEAR(f[1].to_coded(2.379e11), -0.059, 5e-4);
  EXPECT_NEAR(f[2].to_coded(0.164e-3), -0.700, 5e-4);
  const Eigen::MatrixXd coded = latin_hypercube(50, 3, 5);
  const Eigen::MatrixXd back = to_coded(f, to_natural(f, coded));
  EXPECT_LT((back - coded).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Doe, CodedNaturalRoundTripNonSymmetricLevels) {
  // Table 6: sigma_max at 5e8 / 1.5e9 / 5.5e9 Pa; coded 0 is not the midpoint (3e9).
  const Factor s{"sigma_max_Pa", 5e8, 1.5e9, 5.5e9, Coding::kPiecewiseLinear};
  EXPECT_DOUBLE_EQ(s.to_natural(-1.0), 5e8);
  EXPECT_DOUBLE_EQ(s.to_natural(0.0), 1.5e9);
  EXPECT_DOUBLE_EQ(s.to_natural(1.0), 5.5e9);
  EXPECT_DOUBLE_EQ(s.to_natural(0.5), 3.5e9);   // upper piece: 1.5e9 + 0.5 * 4e9
  EXPECT_DOUBLE_EQ(s.to_natural(-0.5), 1.0e9);  // lower piece: 1.5e9 - 0.5 * 1e9
  EXPECT_DOUBLE_EQ(s.to_coded(3e9), 0.375);
  for (double c = -1.7; c <= 1.7; c += 0.05) EXPECT_NEAR(s.to_coded(s.to_natural(c)), c, 1e-12) << c;
  Factor linear = s;
  linear.coding = Coding::kLinear;
  EXPECT_DOUBLE_EQ(linear.to_coded(1.5e9), -0.6) << "straight-line coding puts the centre level off 0";
  EXPECT_DOUBLE_EQ(linear.to_natural(1.0), 5.5e9);
  for (double c = -1.0; c <= 1.0; c += 0.1) EXPECT_NEAR(linear.to_coded(linear.to_natural(c)), c, 1e-12);
  EXPECT_THROW((Factor{"bad", 1.0, 0.5, 2.0}.validate()), std::invalid_argument);
  EXPECT_THROW(to_natural({s}, Eigen::MatrixXd::Zero(2, 2)), std::invalid_argument);
}

TEST(Doe, LevelsTableErrorsNameTheProblem) {
  std::istringstream in("code,x\n-1,1\n1,3\n");
  const DesignTable t = parse_design_table(in, "levels.csv");
  try {
    factors_from_levels_table(t);
    FAIL();
  } catch (const DesignTableError& e) {
    EXPECT_NE(std::string(e.what()).find("lacks code 0"), std::string::npos) << e.what();
  }
  std::istringstream in2("level,x\n-1,1\n0,2\n1,3\n");
  const DesignTable t2 = parse_design_table(in2, "levels.csv");
  try {
    factors_from_levels_table(t2);
    FAIL();
  } catch (const DesignTableError& e) {
    EXPECT_NE(std::string(e.what()).find("valid columns: level, x"), std::string::npos) << e.what();
  }
}

// ---- design tables ----

TEST(DesignTable, CommentsBlankLinesAndCrLf) {
  std::istringstream in("# header comment\n\n  # indented comment\nA, B ,y\r\n-1,+1,2.5e0\r\n\n# mid comment\n1,-1,-3\n");
  const DesignTable t = parse_design_table(in, "t.csv");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"A", "B", "y"}));
  ASSERT_EQ(t.num_rows(), 2u);
  EXPECT_EQ(t.column("B"), (std::vector<double>{1.0, -1.0}));
  EXPECT_EQ(t.column("y"), (std::vector<double>{2.5, -3.0}));
  EXPECT_EQ(t.line_numbers, (std::vector<int>{5, 8}));
}

TEST(DesignTable, ErrorsNameFileLineAndColumn) {
  const auto message = [](const std::string& text) -> std::string {
    std::istringstream in(text);
    try {
      parse_design_table(in, "t.csv");
    } catch (const DesignTableError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const std::string ragged = message("A,B\n1,2\n3\n");
  EXPECT_NE(ragged.find("t.csv:3:"), std::string::npos) << ragged;
  EXPECT_NE(ragged.find("1 cells but the header has 2 columns (A, B)"), std::string::npos) << ragged;
  const std::string cell = message("A,B\n1,2\n3,abc\n");
  EXPECT_NE(cell.find("t.csv:3: column 'B': 'abc' is not a number"), std::string::npos) << cell;
  EXPECT_NE(message("A,B\n1,\n").find("column 'B': '' is not a number"), std::string::npos);
  EXPECT_NE(message("A,B\n1,nan\n").find("not finite"), std::string::npos);
  EXPECT_NE(message("A,A\n").find("duplicate column name 'A'"), std::string::npos);
  EXPECT_NE(message("# only comments\n").find("no header row"), std::string::npos);

  std::istringstream in("A,B\n1,2\n");
  const DesignTable t = parse_design_table(in, "t.csv");
  try {
    t.column("C", "--response");
    FAIL();
  } catch (const DesignTableError& e) {
    EXPECT_STREQ(e.what(), "t.csv: --response: no column 'C'; valid columns: A, B");
  }
  EXPECT_THROW(read_design_table("/nonexistent/dir/x.csv"), DesignTableError);
}

}  // namespace
}  // namespace stalklab::lab
