"""What a user describes a scene with: the rheology laws, heat transfer and
the crust, vents, and the one validator of numbers (:mod:`.checks`)."""
