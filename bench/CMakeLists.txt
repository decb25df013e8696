# bench/: see DESIGN in docs/; targets added as the folder fills.
