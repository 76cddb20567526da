"""The built-in robots' prediction and comparison-method names (no Drake): read by their modules, their
registrations (kinds) and the CLI's choices alike."""

#: Prediction names of the integrator chain (drake_gov.robots.predictions).
CHAIN_PREDICTIONS = ("lyapunov", "vandermonde")
#: Unicycle prediction names per controller (drake_gov.robots.unicycle_predictions).
FORWARD_PREDICTIONS = ("ball", "bounded_cone", "icecream", "truncated_icecream")
HEADWAY_PREDICTIONS = ("headway_circular", "headway_triangular")
UNICYCLE_PREDICTIONS = FORWARD_PREDICTIONS + HEADWAY_PREDICTIONS


def controller_of(prediction: str) -> str:
    """The unicycle controller a prediction name belongs to: "headway" or "forward"."""
    return "headway" if prediction in HEADWAY_PREDICTIONS else "forward"
#: The comparison methods the chain and the unicycle support (drake_gov.baselines: a CBF-QP
#: filter and constant-speed tracking on the same PhD law or unicycle controller).
BASELINES = ("cbf_qp", "constant_speed")
