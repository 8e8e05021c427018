# ftplan's method is the base file, configs/ftplan.yaml, as it is: this overlay is empty on purpose
# (docs/method-settings.md says why each of its settings is what it is).
{}
