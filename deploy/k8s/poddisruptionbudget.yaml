# Keep at least one replica up during voluntary disruptions (node drains).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: gaitpredictd
  labels:
    app.kubernetes.io/name: gaitpredictd
    app.kubernetes.io/part-of: gaitpredict
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: gaitpredictd
