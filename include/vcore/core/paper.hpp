#pragma once
/// @file paper.hpp
/// The paper's values (section IV-A: "In all experiments, the constraint
/// range R of the virtual core is set to xi_max + 0.5 m, the weights
/// lambda_s, lambda_d, lambda_c, lambda_w, lambda_v are set to 1, 0.1, 0.5,
/// 0.5, 0.5, the large obstacle environment threshold delta is set to 4 m,
/// the deviation error threshold tau ... is set to 0.5 m, and T_d is set
/// to 3 s"), defined once: every config that holds one of them takes its
/// default from here.
namespace vcore::paper {

inline constexpr double kLambdaSmooth = 1.0;       ///< lambda_s (eq. 3, 6)
inline constexpr double kLambdaFeasibility = 0.1;  ///< lambda_d (eq. 3, 6)
inline constexpr double kLambdaCollision = 0.5;    ///< lambda_c (eq. 6)
inline constexpr double kLambdaSwarm = 0.5;        ///< lambda_w (eq. 6)
inline constexpr double kLambdaCore = 0.5;         ///< lambda_v (eq. 6)
inline constexpr double kRadiusMargin = 0.5;       ///< R = xi_max + this [m] (eq. 5)
inline constexpr double kLargeObstacleDelta = 4.0; ///< delta [m] (Alg. 1)
inline constexpr double kDeviationTau = 0.5;       ///< tau [m] (eq. 9)
inline constexpr double kCheckHorizon = 3.0;       ///< T_d [s] (eq. 7-8)

}  // namespace vcore::paper
