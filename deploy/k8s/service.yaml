# gaitpredictd Service: a stable ClusterIP in front of the Deployment's
# replicas. Put an Ingress (or the nginx of deploy/nginx) in front for TLS.
apiVersion: v1
kind: Service
metadata:
  name: gaitpredictd
  labels:
    app.kubernetes.io/name: gaitpredictd
    app.kubernetes.io/part-of: gaitpredict
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: gaitpredictd
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
