"""The built-in robots' prediction names (no Drake): read by their modules, their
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
