# Writers, simulator, evaluator: target_sources(fogslam_io PRIVATE ...) and their link dependencies.
