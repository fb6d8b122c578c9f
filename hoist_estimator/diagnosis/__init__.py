"""Missing-effect diagnosis: where the model and a bag's measurements disagree.

``prediction`` runs the model on a bag's measured inputs and predicts its pin readings;
``residual_tests`` localises the disagreement (whiteness, input correlation, frequency bands,
pin pairs, segments, amplitude and load level). ROS-free: numpy/scipy and the physics only.
"""
