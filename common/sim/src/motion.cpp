// Rover kinematics and rig vibration processes.
#include "activelight/sim/motion.h"

#include <algorithm>
#include <cmath>

namespace activelight::sim {

void advancePose(RoverPose& pose, double speedMps, double steeringRad, double dtS)
{
    // Sub-steps keep tight turns accurate whatever the caller's step.
    const int n = std::max(1, static_cast<int>(std::ceil(dtS / 0.02)));
    const double h = dtS / n;
    const double yawRate = speedMps * std::tan(steeringRad) / kWheelbaseM;
    for (int i = 0; i < n; ++i) {
        const double mid = pose.yaw + 0.5 * yawRate * h;
        pose.x += speedMps * std::cos(mid) * h;
        pose.y += speedMps * std::sin(mid) * h;
        pose.yaw += yawRate * h;
    }
}

Vibration::Vibration(std::uint32_t seed, double scale, double roughnessM)
    : rng_(0x5EEDULL * 2654435761ULL + seed), scale_(scale), roughness_(roughnessM)
{
}

double Vibration::pitchSigma(double speedMps) const
{
    const double v = std::abs(speedMps);
    const double deg = scale_ * (0.03 * std::min(1.0, v / 0.3) + 0.35 * v / 2.78) * (0.3 + roughness_ / 0.01);
    return deg * M_PI / 180.0;
}

void Vibration::advance(double dtS, double speedMps)
{
    if (dtS <= 0.0) {
        return;
    }
    constexpr double kTau = 0.12;        // correlation time of the shaking, seconds
    constexpr double kTauSmooth = 0.04;  // second stage: no jerky white-noise component
    const double sp = pitchSigma(speedMps) / std::sqrt(kTau / (kTau + kTauSmooth));
    const double sigma[4] = {sp, 0.7 * sp, 0.3 * sp, sp * 0.4};  // bounce: ~0.4 m per radian of pitch
    const double a = std::exp(-dtS / kTau);
    const double b = std::exp(-dtS / kTauSmooth);
    for (int k = 0; k < 4; ++k) {
        state_[k] = a * state_[k] + sigma[k] * std::sqrt(1.0 - a * a) * rng_.gaussian(1.0);
        out_[k] = b * out_[k] + (1.0 - b) * state_[k];
    }
}

}  // namespace activelight::sim
