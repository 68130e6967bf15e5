# Compares physv2a's QGMM with scikit-learn on the same samples, and checks that an independent
# Gaussian evaluation (scipy) of the exported parameters agrees with `physv2a qgmm score`.
# Usage:
#   cargo run --release -- qgmm train --robot panda --out /tmp/panda.json --save-samples /tmp/s.json
#   python3 scripts/compare_sklearn.py /tmp/s.json /tmp/panda.json   # needs numpy, scipy, scikit-learn
#   cargo run --release -- qgmm score --model /tmp/panda.json --poses /tmp/poses.json --json > /tmp/ours.json
#   python3 scripts/compare_sklearn.py --check /tmp/ours.json
import sys
if sys.argv[1] == "--check":
    import json, numpy as np
    a = np.array(json.load(open(sys.argv[2]))["log_likelihood"])
    for ref in ("/tmp/ref_ll.npy", "/tmp/ref_ll_neg.npy"):
        b = np.load(ref)
        print(ref, "max relative difference", np.max(np.abs(a - b) / np.abs(b)))
    sys.exit(0)
import json, time, numpy as np, sys
from sklearn.mixture import GaussianMixture
X = np.array(json.load(open(sys.argv[1])))
t = time.time()
g = GaussianMixture(n_components=24, covariance_type="full", tol=1e-3, max_iter=100, random_state=0).fit(X)
print("sklearn on the saved (random-sign) samples: %.1f s, %d it, mean ll %.4f" % (time.time() - t, g.n_iter_, g.score(X)))
H = X.copy(); s = np.where(H[:, 6] < 0, -1.0, 1.0); H[:, 3:] *= s[:, None]
t = time.time()
g = GaussianMixture(n_components=24, covariance_type="full", tol=1e-3, max_iter=100, random_state=0).fit(H)
print("sklearn on the same samples canonicalised w>=0: %.1f s, %d it, mean ll %.4f" % (time.time() - t, g.n_iter_, g.score(H)))
m = json.load(open(sys.argv[2]))
from scipy.stats import multivariate_normal
w = np.array(m["weights"]); mu = np.array(m["means"]); cov = np.array(m["covariances"])
ll = np.log(sum(w[k] * multivariate_normal(mu[k], cov[k]).pdf(X) for k in range(len(w))))
print("physv2a model (scipy): mean ll on saved samples %.4f; on the w>=0 hemisphere as a density over rotations (+log 2) %.4f" % (ll.mean(), ll.mean() + np.log(2)))
P = H[:3000]
json.dump(P.tolist(), open("/tmp/poses.json", "w"))
np.save("/tmp/ref_ll.npy", np.log(sum(w[k] * multivariate_normal(mu[k], cov[k]).pdf(P) for k in range(len(w)))))
Pn = P.copy(); Pn[:, 3:] *= -1
np.save("/tmp/ref_ll_neg.npy", np.log(sum(w[k] * multivariate_normal(mu[k], cov[k]).pdf(Pn) for k in range(len(w)))))
