// A reference particle filter in C++ for bench_mcl.py: what "a C++ particle filter with a bearing
// sensor model" costs per step on this machine (issue 13's yardstick), measured beside the Python
// cores in the same run rather than quoted.
//
// One step, as vizloc_mcl's: predict (forward, lateral and rotation noise per sample), weight (per
// beacon: range and bearing to the sample's camera, the pixel it would be seen at, a Gaussian in
// pixels against the image's pixel of that colour, or the miss / false-detection probability), the
// effective sample size, systematic resampling, and the weighted mean pose (circular heading) with
// its covariance. Occlusion between beacons is left out (vizloc's camera model has it), so the
// reference is, if anything, cheaper than the work it stands for.
//
// Input on stdin, whitespace-separated:
//   width height alpha L pixels sigma p_miss p_false
//   B, then B lines "x y"            (beacon positions, one colour each)
//   the image after the motion: B pixels, one per beacon, -1 when not seen
//   the motion: forward lateral rotation; the noise: fractions sigma_xy sigma_theta of the motion,
//   floors floor_xy floor_theta, lateral_ratio (the lateral deviation over the forward one)
//   true pose: x y theta               (each timed step starts from a set around it)
//   then pairs "N repeats"
// Output: one line per pair, "N median_ms", flushed at once (the caller may send the next pair after
// reading it, interleaving these timings with its own).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <vector>

namespace {

struct Pose {
    double x, y, theta;
};

double wrap(double a) {
    a = std::fmod(a + M_PI, 2.0 * M_PI);
    if (a < 0.0) a += 2.0 * M_PI;
    return a - M_PI;
}

struct World {
    double width = 0, height = 0, alpha = 0, range = 0, sigma = 1, p_miss = 0, p_false = 0;
    int pixels = 80;
    std::vector<double> bx, by;
    std::vector<int> seen;
    double forward = 0, lateral = 0, rotation = 0, sigma_xy = 0, sigma_theta = 0;
    double floor_xy = 0, floor_theta = 0, lateral_ratio = 0;
    Pose truth{0, 0, 0};
};

class Filter {
public:
    Filter(const World& world, int n, unsigned seed) : w_(world), rng_(seed), samples_(n), next_(n), weights_(n) {}

    // The set concentrated around the true pose (3 cm, 2 degrees): the tracking phase of a run.
    void converge() {
        std::normal_distribution<double> near(0.0, 0.03), turn(0.0, 0.035);
        for (auto& s : samples_) s = {w_.truth.x + near(rng_), w_.truth.y + near(rng_), wrap(w_.truth.theta + turn(rng_))};
        std::fill(weights_.begin(), weights_.end(), 1.0 / static_cast<double>(samples_.size()));
    }

    void step() {
        predict();
        weigh();
        resample();
        estimate();
    }

    double checksum() const { return mean_[0] + mean_[1] + mean_[2] + cov_[0] + cov_[4] + cov_[8]; }

private:
    void predict() {
        std::normal_distribution<double> unit(0.0, 1.0);
        const double s_xy = std::max(w_.sigma_xy * std::hypot(w_.forward, w_.lateral), w_.floor_xy);
        const double s_t = std::max(w_.sigma_theta * std::fabs(w_.rotation), w_.floor_theta);
        for (auto& s : samples_) {
            const double f = w_.forward + s_xy * unit(rng_);
            const double l = w_.lateral + w_.lateral_ratio * s_xy * unit(rng_);
            const double c = std::cos(s.theta), si = std::sin(s.theta);
            s.x = std::clamp(s.x + c * f - si * l, 0.0, w_.width);
            s.y = std::clamp(s.y + si * f + c * l, 0.0, w_.height);
            s.theta = wrap(s.theta + w_.rotation + s_t * unit(rng_));
        }
    }

    void weigh() {
        const double half = 0.5 * w_.alpha, r2 = w_.range * w_.range;
        const double inv2s2 = 0.5 / (w_.sigma * w_.sigma);
        const double log_miss = std::log(w_.p_miss), log_false = std::log(w_.p_false);
        const std::size_t beacons = w_.bx.size();
        double best = -1e300;
        for (std::size_t k = 0; k < samples_.size(); ++k) {
            const Pose& s = samples_[k];
            double log_p = 0.0;
            for (std::size_t b = 0; b < beacons; ++b) {
                const double dx = w_.bx[b] - s.x, dy = w_.by[b] - s.y;
                int pixel = -1;
                if (dx * dx + dy * dy < r2) {
                    const double delta = wrap(std::atan2(dy, dx) - s.theta);
                    if (std::fabs(delta) < half) {
                        pixel = std::min(w_.pixels - 1, static_cast<int>((0.5 - delta / w_.alpha) * w_.pixels));
                    }
                }
                const int observed = w_.seen[b];
                if (pixel >= 0 && observed >= 0) {
                    const double d = pixel - observed;
                    log_p += std::log((1.0 - w_.p_miss) * std::exp(-d * d * inv2s2) + w_.p_false);
                } else if (pixel >= 0) {
                    log_p += log_miss;
                } else if (observed >= 0) {
                    log_p += log_false;
                }
            }
            weights_[k] = log_p;
            best = std::max(best, log_p);
        }
        double total = 0.0;
        for (double& v : weights_) total += (v = std::exp(v - best));
        double square = 0.0;
        for (double& v : weights_) {
            v /= total;
            square += v * v;
        }
        ess_ = 1.0 / square;
    }

    void resample() {
        const std::size_t n = samples_.size();
        std::uniform_real_distribution<double> start(0.0, 1.0 / static_cast<double>(n));
        double u = start(rng_), cumulative = weights_[0];
        std::size_t i = 0;
        for (std::size_t k = 0; k < n; ++k, u += 1.0 / static_cast<double>(n)) {
            while (u > cumulative && i + 1 < n) cumulative += weights_[++i];
            next_[k] = samples_[i];
        }
        samples_.swap(next_);
        std::fill(weights_.begin(), weights_.end(), 1.0 / static_cast<double>(n));
    }

    void estimate() {
        double sx = 0, sy = 0, sc = 0, ss = 0;
        for (std::size_t k = 0; k < samples_.size(); ++k) {
            const double wk = weights_[k];
            sx += wk * samples_[k].x;
            sy += wk * samples_[k].y;
            sc += wk * std::cos(samples_[k].theta);
            ss += wk * std::sin(samples_[k].theta);
        }
        mean_[0] = sx;
        mean_[1] = sy;
        mean_[2] = std::atan2(ss, sc);
        std::fill(std::begin(cov_), std::end(cov_), 0.0);
        for (std::size_t k = 0; k < samples_.size(); ++k) {
            const double d[3] = {samples_[k].x - mean_[0], samples_[k].y - mean_[1], wrap(samples_[k].theta - mean_[2])};
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) cov_[3 * r + c] += weights_[k] * d[r] * d[c];
        }
    }

    const World& w_;
    std::mt19937_64 rng_;
    std::vector<Pose> samples_, next_;
    std::vector<double> weights_;
    double ess_ = 0.0;
    double mean_[3] = {0, 0, 0};
    double cov_[9] = {};
};

}  // namespace

int main() {
    World w;
    std::size_t beacons = 0;
    if (!(std::cin >> w.width >> w.height >> w.alpha >> w.range >> w.pixels >> w.sigma >> w.p_miss >> w.p_false >> beacons)) {
        std::fprintf(stderr, "pf_reference: malformed header on stdin\n");
        return 2;
    }
    w.bx.resize(beacons);
    w.by.resize(beacons);
    w.seen.resize(beacons);
    for (std::size_t b = 0; b < beacons; ++b) std::cin >> w.bx[b] >> w.by[b];
    for (std::size_t b = 0; b < beacons; ++b) std::cin >> w.seen[b];
    std::cin >> w.forward >> w.lateral >> w.rotation >> w.sigma_xy >> w.sigma_theta >> w.floor_xy >> w.floor_theta >>
        w.lateral_ratio >> w.truth.x >> w.truth.y >> w.truth.theta;
    if (!std::cin) {
        std::fprintf(stderr, "pf_reference: malformed world on stdin\n");
        return 2;
    }
    int n = 0, repeats = 0;
    double sink = 0.0;
    while (std::cin >> n >> repeats) {
        Filter filter(w, n, 1u);
        std::vector<double> times;
        for (int r = 0; r < repeats + 1; ++r) {
            filter.converge();  // outside the timing, before each step, as bench_mcl's tracking rows
            const auto t0 = std::chrono::steady_clock::now();
            filter.step();
            const auto t1 = std::chrono::steady_clock::now();
            if (r > 0) times.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
            sink += filter.checksum();
        }
        std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
        std::printf("%d %.6f\n", n, times[times.size() / 2]);
        std::fflush(stdout);  // bench_mcl asks for a block at a time, between its own
    }
    std::fprintf(stderr, "checksum %g\n", sink);
    return 0;
}
