"""Programs on top of the client: actctl, the conformance kit, the demo, rerun."""
