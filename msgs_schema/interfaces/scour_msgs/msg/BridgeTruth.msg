# The simulated bridge against the design model (tests and studies only; nodes never read it):
# the scenario's truth block (bridge_model.config.Factors). Published once per run, latched.
std_msgs/Header header
float64 soil_stiffness_factor
float64 deck_e_factor
float64 substructure_e_factor
float64 mass_factor
string soil_profile
