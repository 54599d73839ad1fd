"""The model's inputs: presets, parameter files, the aircraft library, runway surfaces, and the
validated design table built from them (docs/model.md §14-17)."""
