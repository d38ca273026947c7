"""vs_recognition: 3-D marker pose recognition by a 1-Step GA on raw stereo colour images, with motion
feed-forward (Song & Minami 2010, Sec. 2, Eq. 1-3), plus a classical OpenCV baseline for comparison.

Pure cores (numpy / OpenCV / Pinocchio, no rclpy):

* ``model``      -- the 3-D marker model: ψ -> ball centres in Σ_C -> pixels in both cameras, vectorised
* ``fitness``    -- the model-matching fitness on raw RGB (inner disc vs surrounding strip)
* ``ga``         -- the 1-Step GA: one generation per stereo pair, persistent population
* ``mff``        -- motion feed-forward J_M(q, ψ) q̇ Δt (Eq. 1-3)
* ``baseline``   -- colour segmentation -> centroids -> triangulation -> rigid fit
* ``recogniser`` -- the estimator cores behind one interface (``Recogniser``, ``BaselineRecogniser``),
                    a status enum and the ``Estimate`` they return
* ``pairing``    -- stereo pairing by exact stamp, frame-stamped joint-state buffer, newest-wins slot

Thin node: ``node`` (``vs-recognition``).
"""
