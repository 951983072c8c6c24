# Where the locator believes the bridge is losing foundation support.
uint8 LOCATION_NONE=0
uint8 LOCATION_LHS=1
uint8 LOCATION_PIER=2
uint8 LOCATION_RHS=3
uint8 LOCATION_SEVERAL=4
# Scour (the alarm modes moved), but the data cannot tell which support: `supports` is empty and
# `candidates` holds the sets it is between
uint8 LOCATION_UNDETERMINED=5
# One support of a bridge file's that is not one of the paper's three: its name is in `supports`
uint8 LOCATION_SUPPORT=6
std_msgs/Header header
uint32 pass_id
uint8 location
# Every support that moved, by its name (the paper's: lhs, pier, rhs; a bridge file's own)
string[] supports
# Modes and their shifts from the baseline (%), same order
string[] modes
float64[] shifts_percent
# Sensors whose windows were used
string[] sensors_used
# Posterior probability of these supports against the best other set (equal priors)
float64 confidence
# The claim's runner-up: the best support set in which a named support (or, when undetermined,
# the best candidate's) is not scoured; and log10 of the odds against it (the likelihood ratio;
# +inf when no such set). A support set is named only at odds of at least 10 to 1 (the locator's
# location_log10_odds).
string[] runner_up
float64 runner_up_log10_odds
# LOCATION_UNDETERMINED: the support sets the alert is between, best first, each "+"-joined
# ("pier", "lhs+pier"), and why they cannot be told apart
string[] candidates
string undetermined
# Estimated scour depth per support in `supports` (m below the pile head) and its 1σ
float64[] depths_m
float64[] depth_sigma_m
float64 window_start_s
float64 window_end_s
# Traffic streams: usable free-vibration windows per hour of the stream so far, per mode
# (empty for pass scenarios).
string[] window_modes
float64[] windows_per_hour
# Who signed this alert, and the Ed25519 signature over every field above and the signer's name
# (msgs_schema.signing). Empty: unsigned — a reader shows it as untrusted, never as scour.
string signer
uint8[] signature
