"""The robot models: the thesis' tables (``params``), the real NAO H25's figures (``nao_h25``), the modified-DH leg
chain (``dh``), the URDF generator (``urdfgen``) and the Pinocchio models loaded from it (``robots``)."""
