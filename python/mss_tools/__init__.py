"""Python helpers shared by the test suite (tests/) and the studies (runs/): the validation cases
and their CalculiX references, and the explicit stable-step check."""
