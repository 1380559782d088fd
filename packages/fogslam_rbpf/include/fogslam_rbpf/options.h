#ifndef FOGSLAM_RBPF_OPTIONS_H_
#define FOGSLAM_RBPF_OPTIONS_H_

#include <string>
#include <vector>

#include "fogslam_io/log_reader.h"

namespace fogslam_rbpf {

enum class ProposalMode {
  kPaper,     // Grisetti 2007: K poses around the match, draw from their Gaussian, w *= eta
  kGmapping,  // published GMapping code: match from a motion-model sample, keep the
              // match, w *= p(z | m, match)
};

// Every tunable of the filter, with units in the names. Defaults are GMapping's
// (openslam / ROS defaults) unless a comment says otherwise. Loaded from an .ini file by
// LoadOptions; every key of the [slam] section is the field name.
struct FilterOptions {
  // Map.
  double resolution_m = 0.05;
  // Laser. Beams longer than usable_range_m are cut there and only clear cells;
  // "no return" beams (LaserScan::valid == 0) are skipped unless no_return_clears.
  double usable_range_m = 30.0;
  bool no_return_clears = false;
  // Matcher (GMapping: sigma = gsigma, kernelSize, lstep, astep, iterations, lsigma,
  // lskip, minimumScore). The *_m2 values are GMapping's "sigma", a variance in m^2.
  double score_sigma_m2 = 0.05;
  double likelihood_sigma_m2 = 0.075;
  double null_likelihood = -0.5;  // per unmatched beam, before / likelihood_sigma_m2
  int kernel_size = 1;            // search (2k+1)^2 cells around each endpoint
  double occupancy_threshold = 0.25;
  // Also require the cell one step back along the beam not to be occupied (GMapping's
  // intent; its code computes that offset with world2map of a difference vector, which
  // in effect disables the check). Off by default: on grazing beams it rejects the true
  // wall cell and biases matches towards the robot.
  bool free_cell_check = false;
  double match_linear_step_m = 0.05;
  double match_angular_step_rad = 0.05;
  int match_refinements = 3;
  int match_max_iterations = 100;  // guard; GMapping has none
  int beam_skip = 0;               // hill climbing scores every (beam_skip+1)-th hit
  int likelihood_beam_skip = 0;    // likelihood (proposal, weights): every (n+1)-th hit
  double min_score = 0.0;          // below: the match failed -> motion model
  // Wide search when hill climbing ends poorly (fogslam's, off by default): when the
  // score is below wide_match_score_fraction times the number of matching beams (each
  // beam scores at most 1), the score is evaluated at the starts x + (i, j) *
  // wide_match_linear_m, theta + k * wide_match_angular_rad for i, j in [-1, 1], k in
  // [-wide_match_angular_steps, wide_match_angular_steps], hill climbing runs again from
  // the wide_match_climbs best of them, and the best of all matches is kept.
  double wide_match_score_fraction = 0.0;  // 0: off
  double wide_match_linear_m = 0.15;
  double wide_match_angular_rad = 0.05;
  int wide_match_angular_steps = 3;
  int wide_match_climbs = 3;
  // Loop-closure search on re-entering old map (fogslam's, off by default). A particle
  // whose match lies within loop_search_radius_m of a node of its own trajectory at
  // least loop_search_min_age_steps steps older, while one of its last
  // loop_search_window_steps nodes did not (it has just come back to a place it mapped
  // long ago), scores the scan on a coarse grid (cells of loop_search_coarse_m, each
  // marked when a cell of the map in it is occupied, its neighbours half) at every
  // translation within +-loop_search_linear_m of the match in steps of one coarse cell
  // and every heading within +-loop_search_angular_rad (steps that move the farthest
  // hit used by one coarse cell; hits within loop_search_max_range_m), climbs from the
  // loop_search_candidates best (distinct) poses, and takes the best climb when its score
  // exceeds (1 + loop_search_score_margin) times the local match's. A taken closure
  // moves the particle's previous pose by the same correction, so the motion model
  // weighs this step's motion, not the drift it corrects. All of it is a function of the
  // particle's state and the scan.
  double loop_search_linear_m = 0.0;  // 0: off
  double loop_search_angular_rad = 0.07;
  double loop_search_coarse_m = 0.2;
  double loop_search_max_range_m = 30.0;
  int loop_search_candidates = 4;
  double loop_search_score_margin = 0.2;
  double loop_search_radius_m = 5.0;
  int loop_search_min_age_steps = 200;
  int loop_search_window_steps = 3;
  // Proposal.
  ProposalMode proposal = ProposalMode::kPaper;
  // Where hill climbing starts in the paper mode: false = the odometry prediction x ⊕ u
  // (the paper), true = a motion-model sample as GMapping does (scaled as below), which
  // gives particles different starts when the odometry error exceeds the matcher's basin.
  bool match_from_motion_sample = false;
  // GMapping draws the motion sample once per laser reading, so over the n readings
  // between processed scans its noise grows only as sqrt(n); the shortcut draws once per
  // processed scan with the motion sigmas times this factor (~1/sqrt(10), intel-like).
  double gmapping_motion_scale = 0.3;
  int proposal_half_steps = 1;  // K = (2h+1)^3 poses around the match
  double proposal_linear_step_m = 0.02;
  double proposal_angular_step_rad = 0.01;
  double proposal_min_sigma_m = 0.002;  // floor on the drawn Gaussian's std
  double proposal_min_sigma_rad = 0.001;
  // Odometry motion model (GMapping srr, srt, str, stt).
  double motion_srr = 0.1;  // m/m
  double motion_srt = 0.2;  // rad/m
  double motion_str = 0.1;  // m/rad
  double motion_stt = 0.2;  // rad/rad
  // Process a scan early when the laser's heading change since the last processed scan
  // (ScanOdometry, coordination.h: each scan read matched against a keyframe scan, used
  // when the match finds a mapped cell for at least scan_odometry_min_matched of the
  // matching beams, a new keyframe after scan_odometry_keyframe_m / _rad) differs from
  // the wheels' by scan_odometry_trigger_rad: the matcher's first angular step
  // (match_angular_step_rad), beyond which hill climbing from the odometry prediction
  // starts a step or more away from the true heading (docs/filter.md: at 0.1 rad, two
  // steps, intel mapped at 0.043 m / 1.73 deg, fr079 with its 0.1 s odometry lead lost a
  // loop on 3 seeds of 10; at 0.05 rad 0.040 m / 1.29 deg and 0.047 m at every seed). Only the
  // heading: a match against one keyframe scan slides along corridors, and processing
  // more scans there made a long-corridor world worse (random world 8: 0.10 m with 152
  // processed scans, 0.67 m with 518 when 0.2 m of translation also triggered).
  bool scan_odometry = true;
  double scan_odometry_min_matched = 0.75;
  double scan_odometry_keyframe_m = 0.5;
  double scan_odometry_keyframe_rad = 0.25;
  double scan_odometry_trigger_rad = 0.05;
  // Gating and resampling.
  double linear_update_m = 1.0;
  double angular_update_rad = 0.5;
  double resample_threshold = 0.5;  // resample when N_eff < threshold * N
  // Weights are normalised as exp((lw - max) / (obs_gain * N)) (GMapping ogain).
  double obs_gain = 3.0;

  // Empty when valid; otherwise one message per bad field, naming it.
  std::vector<std::string> Validate() const;
};

// Reads `path` (an .ini with a [slam] section) over the defaults. Throws
// std::runtime_error naming the file and every unknown key, bad value or failed
// Validate() field.
FilterOptions LoadOptions(const std::string& path);

// The keys LoadOptions accepts in [slam], sorted.
std::vector<std::string> FilterOptionKeys();

// The [reader] section of the same file over fogslam_io's defaults: how the log is read
// (keys: odometry_lead_s, max_range_m, fogslam_io::ReaderOptions). Throws std::runtime_error naming
// the file and every unknown key or bad value. LoadOptions checks this section too.
fogslam_io::ReaderOptions LoadReaderOptions(const std::string& path);

// The shipped config for a log: by --config when given, else by the log's header or
// file name (intel, aces, fr079, mit-killian, sim), else "" (use the defaults).
std::string ShippedConfigDir();
std::string ChooseConfig(const std::string& log_path, const std::string& log_header);

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_OPTIONS_H_
